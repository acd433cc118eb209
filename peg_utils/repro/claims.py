"""results/claims.md: one row per claim of the paper, its evidence (metrics rows) and a verdict.

A claim's verdict comes from the verdicts of its evidence rows (`summary.VERDICT_RULE`): *reproduced*
when every row is consistent, equal or meets its bound; *not reproduced* when every row differs or
misses; *partly* when some rows pass and others fail or are inconclusive; *inconclusive* when no row
fails or passes but some are inconclusive (the intervals are too wide to tell; more seeds or layouts
would decide). A claim whose evidence is simulated or absent is *not testable here*, with what would
make it testable. A claim decided by reading figures is marked *(judgement)* with its reason.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from .summary import BAD, GOOD, MISSING, UNSURE, value_text


@dataclass(frozen=True)
class Claim:
    """A claim of the paper: where, what it says (paraphrased, with its numbers), the metrics rows
    that test it, and, for a claim no row can decide, the judgement or what would make it testable."""

    section: str
    statement: str
    keys: tuple[str, ...] = ()
    judgement: str | None = None  # "verdict: reason" for a claim read off figures, not decided by rows
    untestable: str | None = None  # why it cannot be tested here and what would make it testable


CLAIMS = (
    Claim("Sec. 4.1, grid world", "PeGLearn's reward reaches the user DAG's success rate (80% vs 81%, p = 0.2)",
          ("grid5_p0.2_difference_peglearn_manual", "grid8_p0.2_difference_peglearn_manual",
           "grid15_p0.2_difference_peglearn_manual", "grid5_p0.2_success_peglearn", "grid8_p0.2_success_peglearn",
           "grid15_p0.2_success_peglearn")),
    Claim("Sec. 4.1, grid world", "The learned performance graphs are similar to the user's DAG",
          ("grid_dags_same_ordering",)),
    Claim("Sec. 4.1, grid world", "PeGLearn and the user DAG lead to the same policies",
          ("grid5_policy_agreement", "grid8_policy_agreement", "grid15_policy_agreement"),
          judgement="partly: the greedy policies agree on most, not all, of the optimally reachable cells (our "
                    "reading of 'same'; the paper gives no number), less on the larger grids"),
    Claim("Sec. 4.1, grid world", "PeGLearn adds at most 2 s to reward inference", ("peglearn_overhead_s",)),
    Claim("Sec. 4.1, grid world", "PeGLearn needs at least 4x fewer demonstrations than IRL",
          ("grid8_m_needed_ratio_irl",)),
    Claim("Sec. 4.1, 2D car", "The learned DAG of the 2D driving task is the paper's figure (phi1 on top)",
          ("car2d_dag_edges_matched", "car2d_dag_edges_reversed", "car2d_dag_edges_extra")),
    Claim("Sec. 4.1, 2D car", "The learned rewards follow the task's entities: high at the goal, low near the "
          "obstacle", ("car2d_reward_goal_minus_obstacle_peglearn", "car2d_reward_goal_minus_obstacle_manual")),
    Claim("Sec. 4.2, MiR100", "PPO succeeds about as often on PeGLearn's reward as on the expert's (79% vs 81%)",
          ("mir_ppo_difference_peglearn_expert", "mir_ppo_success_peglearn", "mir_ppo_success_expert")),
    Claim("Sec. 4.2, MiR100", "D4PG succeeds about as often on PeGLearn's reward as on the expert's (90% vs 93%; "
          "TD3 here)", ("mir_offpolicy_difference_peglearn_expert", "mir_offpolicy_success_peglearn",
                        "mir_offpolicy_success_expert")),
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
    if claim.judgement:
        return claim.judgement.split(":")[0] + " (judgement)"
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


def claims_table(summary: list[dict]) -> list[dict]:
    """Every claim with its evidence text and verdict, from the summary's rows (`summary_rows`)."""
    rows = {r["key"]: r for r in summary}
    out = []
    for claim in CLAIMS:
        evidence = "; ".join(f"`{k}` = {value_text(rows[k])} ({rows[k]['verdict'] or rows[k]['kind']})"
                             for k in claim.keys if k in rows)
        note = claim.untestable or (claim.judgement.split(":", 1)[1].strip() if claim.judgement else "")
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
    lines += ["", "In all: " + ", ".join(f"{n} {v}" for v, n in counts.items()) + f", of {len(table)} claims."]
    return "\n".join(lines) + "\n"
