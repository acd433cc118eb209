"""results/claims.md: one row per claim of the paper, its evidence (metrics rows) and a verdict.

A claim's verdict comes from the verdicts of its evidence rows (each judged by one of `summary.RULES`): *reproduced*
when every row is consistent, equal or meets its bound; *not reproduced* when every row differs or
misses; *partly* when some rows pass and others fail or are inconclusive; *inconclusive* when no row
fails or passes but some are inconclusive (the intervals are too wide to tell; more seeds or layouts
would decide). A claim whose evidence is simulated or absent is *not testable here*, with what would
make it testable. No verdict is typed by hand: a claim without a number in the paper states how it is
read, and rows built on that reading decide it.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from .summary import BAD, GOOD, MISSING, RULES, UNSURE, value_text


@dataclass(frozen=True)
class Claim:
    """A claim of the paper: where, what it says (paraphrased, with its numbers; how a claim without a
    number is read), the metrics rows that test it, and, for a claim no row can test, what would make it
    testable."""

    section: str
    statement: str
    keys: tuple[str, ...] = ()
    untestable: str | None = None  # why it cannot be tested here and what would make it testable


CLAIMS = (
    Claim("Sec. 4.1, grid world", "PeGLearn's reward reaches the user DAG's success rate (parity of 80% and 81%, "
          "p = 0.2; paired by layout)",
          ("grid5_p0.2_difference_peglearn_manual", "grid8_p0.2_difference_peglearn_manual",
           "grid15_p0.2_difference_peglearn_manual")),
    Claim("Sec. 4.1, grid world", "At p = 0.2 both DAGs' rewards reach about 80% success (the paper's 80% and 81%; "
          "grid size not stated, so every size is compared)",
          ("grid5_p0.2_success_peglearn", "grid8_p0.2_success_peglearn", "grid15_p0.2_success_peglearn",
           "grid5_p0.2_success_manual", "grid8_p0.2_success_manual", "grid15_p0.2_success_manual")),
    Claim("Sec. 4.1, grid world", "The learned performance graphs are similar to the user's DAG (read as: its "
          "edges learned in their direction, and the demonstrations ranked alike)",
          ("grid_dag_user_edges_matched", "grid_dag_user_edges_reversed", "grid_demo_ranking_identical")),
    Claim("Sec. 4.1, grid world", "PeGLearn and the user DAG lead to the same policies (read as: as alike as two "
          "training seeds of one DAG)",
          ("grid5_policy_agreement_minus_seed_agreement", "grid8_policy_agreement_minus_seed_agreement",
           "grid15_policy_agreement_minus_seed_agreement")),
    Claim("Sec. 4.1, grid world", "PeGLearn adds at most 2 s to reward inference", ("peglearn_overhead_s",)),
    Claim("Sec. 4.1, grid world", "PeGLearn needs at least 4x fewer demonstrations than IRL",
          ("grid8_m_needed_ratio_peglearn_over_irl",)),
    Claim("Sec. 4.1, 2D car", "The learned DAG of the 2D driving task is the paper's figure (phi1 on top)",
          ("car2d_dag_edges_matched", "car2d_dag_edges_reversed", "car2d_dag_edges_extra")),
    Claim("Sec. 4.1, 2D car", "The learned rewards follow the task's entities: high at the goal, low near the "
          "obstacle (checked against shuffled-score and random-DAG controls)",
          ("car2d_reward_beats_controls", "car2d_reward_goal_minus_obstacle_peglearn",
           "car2d_reward_goal_minus_obstacle_manual")),
    Claim("Sec. 4.2, MiR100", "PPO succeeds about as often on PeGLearn's reward as on the expert's (79% vs 81%)",
          ("mir_ppo_difference_peglearn_expert", "mir_ppo_success_peglearn", "mir_ppo_success_expert")),
    Claim("Sec. 4.2, MiR100", "At the paper's 3e6 steps, PPO succeeds about as often on PeGLearn's reward as on "
          "the expert's (79% vs 81%)",
          ("mir_ppo_paper_budget_difference_peglearn_expert", "mir_ppo_paper_budget_success_peglearn",
           "mir_ppo_paper_budget_success_expert")),
    Claim("Sec. 4.2, MiR100", "D4PG succeeds about as often on PeGLearn's reward as on the expert's (90% vs 93%; "
          "TD3 here)", ("mir_offpolicy_difference_peglearn_expert", "mir_offpolicy_success_peglearn",
                        "mir_offpolicy_success_expert")),
    Claim("Sec. 4.2, MiR100", "At 3e6 steps (the paper's PPO budget; it gives D4PG's in hours), TD3 succeeds about "
          "as often on PeGLearn's reward as on the expert's (D4PG: 90% vs 93%)",
          ("mir_td3_paper_budget_difference_peglearn_expert", "mir_td3_paper_budget_success_peglearn",
           "mir_td3_paper_budget_success_expert")),
    Claim("Sec. 4.2, MiR100", "Agents trained on PeGLearn's reward beat the demonstrations (+29 points PPO, "
          "+40 D4PG)", ("mir_improvement_over_demos_ppo", "mir_improvement_over_demos_offpolicy")),
    Claim("Sec. 4.2, MiR100", "The learned reward increases towards the goal (reward maps; checked against "
          "shuffled-score and random-DAG controls)", ("mir_reward_map_beats_controls",)),
    Claim("Sec. 4.1-4.2", "Reward inference takes under 30 s",
          ("car2d_reward_inference_s_peglearn", "car2d_reward_inference_s_manual", "mir_reward_inference_s")),
    Claim("Sec. 4.3, user study", "H1/H2: participants' rankings are closer to PeGLearn's (PH) than to the "
          "K-means + SVM (KH) and random (RH) ones", ("survey_mean_PH", "survey_mean_KH", "survey_mean_RH"),
          untestable="the 146 participants' answers are not public, so our survey rows are simulated; their AMT "
                     "responses would make it testable with the same two-way ANOVA"),
    Claim("App. JIGSAWS", "The Knot-Tying performance graphs per expertise are the paper's figure",
          ("knot_E_edges_matched", "knot_I_edges_matched", "knot_N_edges_matched", "knot_all_edges_matched",
           "knot_edges_matched_total")),
    Claim("App. JIGSAWS", "All three levels of surgeons perform best on Q and TM (the text's reading; the paper's "
          "own per-level graphs put TM at the sink)",
          ("jigsaws_levels_best_on_Q_and_TM",)),
)


def claim_verdict(claim: Claim, rows: dict[str, dict]) -> str:
    """The verdict of one claim from its rows' verdicts (module doc)."""
    if claim.untestable:
        return "not testable here"
    missing = [k for k in claim.keys if k not in rows or rows[k].get("verdict") == MISSING]
    if missing:
        return f"not run ({', '.join(missing)} missing)"
    found = {rows[k]["verdict"] for k in claim.keys}
    good, bad, unsure = found & GOOD, found & BAD, found & UNSURE
    unjudged = [k for k in claim.keys if rows[k]["verdict"] not in GOOD | BAD | UNSURE]
    if unjudged:
        raise ValueError(f"claim {claim.statement!r}: its evidence rows {unjudged} have no verdict (a paper value and "
                         "a number are needed, or the row must be a setup or simulated one)")
    if good and not bad and not unsure:
        return "reproduced"
    if bad and not good and not unsure:
        return "not reproduced"
    if good:
        return "partly"
    return "inconclusive" if not bad else "not reproduced (rest inconclusive)"


#: A bound met with the value below this share of the bound is flagged: it could not have failed here.
FAR_FROM_BINDING = 0.01


def _far_from_binding(claim: Claim, rows: dict[str, dict]) -> str:
    """A note for the claim's bound rows met with room to spare (`FAR_FROM_BINDING`): true, but no test."""
    loose = [f"`{k}` is {rows[k]['reproduced'] / rows[k]['paper']:.2%} of its bound"
             for k in claim.keys if k in rows and rows[k].get("bound") == "upper" and rows[k]["verdict"] == "bound met"
             and rows[k]["paper"] and 0 <= rows[k]["reproduced"] < FAR_FROM_BINDING * rows[k]["paper"]]
    return ("a bound that cannot bind at this scale (" + "; ".join(loose) + "): met, but no test of the claim"
            if loose else "")


def _verdict_note(row: dict) -> str:
    """`` (verdict)`` after a row's value in a claim's evidence; nothing for a missing value, which says so itself."""
    return "" if row["verdict"] == MISSING else f" ({row['verdict'] or row['kind']})"


def claims_table(summary: list[dict]) -> list[dict]:
    """Every claim with its evidence text and verdict, from the summary's rows (`summary_rows`)."""
    rows = {r["key"]: r for r in summary}
    out = []
    for claim in CLAIMS:
        evidence = "; ".join(f"`{k}` = {value_text(rows[k])}" + _verdict_note(rows[k]) for k in claim.keys if k in rows)
        note = claim.untestable or _far_from_binding(claim, rows)
        out.append({"section": claim.section, "statement": claim.statement, "evidence": evidence,
                    "verdict": claim_verdict(claim, rows), "note": note})
    return out


def claims_text(summary: list[dict]) -> str:
    """The text of claims.md: the claims table and the rule behind its verdicts, from the rows of
    `summary_rows`."""
    table = claims_table(summary)
    lines = ["# The paper's claims: reproduced or not", "",
             "Generated by `python -m peg_utils.repro summary` from `results/*/metrics.json`. "
             + " ".join(__doc__.split("\n\n")[1].split()), "",
             "| paper | claim | our evidence: metric = value [95% interval] (row verdict) | verdict |",
             "|---|---|---|---|"]
    for c in table:
        note = f" {c['note'][:1].upper()}{c['note'][1:]}." if c["note"] else ""
        lines.append(f"| {c['section']} | {c['statement']} | {c['evidence'] or '-'} | **{c['verdict']}**.{note} |")
    counts = Counter(c["verdict"].split(" (")[0] for c in table)
    lines += ["", "In all: " + ", ".join(f"{n} {v}" for v, n in counts.items()) + f", of {len(table)} claims.", "",
              "The row rules (`results/summary.md` names the one behind each row's verdict), and when each entered "
              "the repository relative to the results it judges:", ""]
    lines += [f"* **{name}**: {rule.text}. *Entered*: {rule.entered}." for name, rule in RULES.items()]
    return "\n".join(lines) + "\n"
