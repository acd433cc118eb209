"""results/summary.md and summary.csv: every metrics row beside the paper's number, with a verdict
from the interval rule below; and the README block (claims, then wall times), all generated."""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

from ..io import replace_files
from . import MetricsError, read_metrics, results_dir

#: Units of quantities on [0, 1] (success rates and their differences): their 95% interval is
#: informative when its half-width is at most RATE_HALF_WIDTH; any other quantity's when it is at most
#: RELATIVE_HALF_WIDTH x |paper|. The half-width is the unclipped one when the row records it
#: (``half_width``): clipping to [0, 1] never makes an interval informative.
RATE_UNITS = {"fraction"}
RATE_HALF_WIDTH, RELATIVE_HALF_WIDTH = 0.2, 0.25


@dataclass(frozen=True)
class Rule:
    """A rule that turns a metrics row into a verdict: what it says and when it entered the repository
    relative to the results it judges (from the git history)."""

    text: str
    entered: str


#: Every row is judged by exactly one of these (`row_rule`); summary.md names it beside each verdict and
#: claims.md prints them all.
RULES = {
    "interval": Rule(
        "a row with a 95% interval is *consistent* when the paper's value lies inside it and the interval is "
        f"informative (unclipped half-width <= {RATE_HALF_WIDTH} for a rate or a difference of rates, "
        f"<= {RELATIVE_HALF_WIDTH:.0%} of the paper's value otherwise), *inconclusive* when the paper's value lies "
        "inside an uninformative interval, and *differs* when it lies outside; without an interval, *no interval*",
        "commit 68b1fda (2026-12-16), after the first results of notebooks 01-05 had been committed (2026-12-12) "
        "and seen; the unclipped half-width since 2026-12-20"),
    "parity": Rule(
        "a difference whose paper reading is 'the same' (a row with a ``margin``) is *consistent* (parity) when its "
        "95% interval lies inside +-margin, *differs* when the interval lies wholly outside it, and *inconclusive* "
        "otherwise",
        "notebook 01's +-0.10 parity margin since commit 51877cd (2026-12-16), the commit that also first ran and "
        "committed the 5-layout results it judges (git cannot order the two within one commit); the summary "
        "uses it since 2026-12-20, after the results had been seen"),
    "count": Rule(
        "a count (the paper's value and ours both integers) is *equal* or *differs* by equality alone; its "
        "bootstrap figures (shown beside it) say how fragile the count is, and are not an interval",
        "commit 68b1fda (2026-12-16), after the results had been seen; the bootstrap figures since 56a660a "
        "(2026-12-17)"),
    "bound": Rule(
        "a bound (the paper says < or >) is *bound met* when the whole 95% interval (the value itself without one) "
        "lies on the bound's side, *bound missed* when the whole interval lies beyond it, and *inconclusive* when "
        "the interval straddles it",
        "commit 68b1fda (2026-12-16), after the results had been seen; the straddling case (no bound row had an "
        "interval before) since 2026-12-20"),
}
VERDICT_RULE = ("Verdicts: each row is judged by one named rule. " +
                "; ".join(f"*{name}*: {rule.text}" for name, rule in RULES.items()) +
                ". Setup rows (design constants, equal by construction) and simulated rows (invented data) get no "
                "verdict. Each row's interval says what it covers (seeds, layouts, resamples).")
GOOD, BAD, UNSURE = {"consistent", "equal", "bound met"}, {"differs", "bound missed"}, {"inconclusive"}
#: The verdict of a result row whose value is recorded as missing (null): shown, never judged.
MISSING = "missing"


def _number(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def row_rule(row: dict) -> str:
    """The name of the rule (`RULES`) that judges a metrics row: ``parity`` for a row with a margin, ``bound``
    for a bound, ``count`` for integers on both sides, ``interval`` otherwise; '' for setup and simulated rows."""
    if row.get("kind") in ("setup", "simulated"):
        return ""
    if row.get("margin") is not None:
        return "parity"
    if row.get("bound"):
        return "bound"
    if isinstance(row.get("paper"), int) and isinstance(row.get("reproduced"), int) and not any(
            isinstance(row.get(k), bool) for k in ("paper", "reproduced")):
        return "count"
    return "interval"


def verdict(paper, reproduced, bound: str | None = None, ci95=None, unit: str = "", kind: str | None = None,
            margin: float | None = None, half_width: float | None = None) -> str:
    """The row verdict of its rule (`RULES`, `row_rule`); `MISSING` for a result recorded as missing (null)
    beside a paper value; '' when the paper or we give no scalar (or for setup/simulated rows).
    ``half_width``: the interval's unclipped half-width, when the row records it."""
    rule = row_rule({"kind": kind, "margin": margin, "bound": bound, "paper": paper, "reproduced": reproduced})
    if not rule:
        return ""
    if rule == "parity":
        if not _number(reproduced):
            return MISSING
        if ci95 is None:
            return "no interval"
        lo, hi = ci95
        return "consistent" if -margin < lo and hi < margin else "differs" if lo >= margin or hi <= -margin \
            else "inconclusive"
    if reproduced is None and _number(paper):
        return MISSING
    if not (_number(paper) and _number(reproduced)):
        return ""
    lo, hi = (ci95 if ci95 is not None else (reproduced, reproduced))
    if rule == "bound":
        inside, beyond = (hi <= paper, lo > paper) if bound == "upper" else (lo >= paper, hi < paper)
        return "bound met" if inside else "bound missed" if beyond or ci95 is None else "inconclusive"
    if rule == "count":
        return "equal" if paper == reproduced else "differs"
    if ci95 is None:
        return "no interval"
    if not lo <= paper <= hi:
        return "differs"
    half = (hi - lo) / 2 if half_width is None else half_width
    allowed = RATE_HALF_WIDTH if unit in RATE_UNITS else RELATIVE_HALF_WIDTH * abs(paper)
    return "consistent" if half <= allowed + 1e-12 else "inconclusive"


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else str(v)
    if isinstance(v, list) and len(v) > 6:
        return "[" + ", ".join(_fmt(x) for x in v[:6]) + ", ...]"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def value_text(row: dict) -> str:
    """The reproduced value with its 95% interval, e.g. ``0.637 [0.351, 0.922]``."""
    ci = row.get("ci95")
    if row["reproduced"] is None and _number(row["paper"]):
        return "missing (no value recorded)"
    text = _fmt(row["reproduced"]) + (f" [{_fmt(ci[0])}, {_fmt(ci[1])}]" if ci else "")
    if "bootstrap_p_at_least_point" in row:  # a count judged by equality: how fragile it is, not an interval
        text += (f" (bootstrap: P(>= {_fmt(row['reproduced'])}) = {_fmt(row['bootstrap_p_at_least_point'])}, "
                 f"P(all {_fmt(row['paper'])}) = {_fmt(row['bootstrap_p_all_paper_edges'])})")
    return text


def summary_rows(root: Path) -> list[dict]:
    """One row per metrics row of every ``<root>/*/metrics.json``, sorted by notebook."""
    out, seen = [], {}
    for path in sorted(root.glob("*/metrics.json")):
        doc = read_metrics(path)
        for r in doc["rows"]:
            if r["key"] in seen:
                raise MetricsError(f"{path}: key {r['key']!r} is also in {seen[r['key']]}; a key names one row")
            seen[r["key"]] = path
            num = _number(r["paper"]) and _number(r["reproduced"])
            ci = r.get("ci95")
            if ci is not None and _number(r["reproduced"]) and not ci[0] <= r["reproduced"] <= ci[1]:
                raise MetricsError(f"{path}: row {r['key']!r} = {r['reproduced']} lies outside its own interval {ci}: "
                                   "an interval must cover its point (a count at its ceiling gets bootstrap "
                                   "probabilities, not an interval)")
            judged = verdict(r["paper"], r["reproduced"], r.get("bound"), ci, r["unit"], r.get("kind"),
                             r.get("margin"), r.get("half_width"))
            out.append({"notebook": doc["notebook"], "key": r["key"], "label": r["label"],
                        "paper": r["paper"], "reproduced": r["reproduced"], "ci95": ci, "unit": r["unit"],
                        "difference": (r["reproduced"] - r["paper"]) if num else None, "verdict": judged,
                        "rule": row_rule(r) if judged not in ("", MISSING) else "", "margin": r.get("margin"),
                        "bound": r.get("bound"), "kind": r.get("kind") or "result",
                        "runtime_s": doc.get("runtime_s"), "budget": doc.get("budget"),
                        "git_commit": doc.get("git_commit")})
    return out


def runtime_table(rows: list[dict], root: Path) -> list[str]:
    """Markdown lines: each notebook's budget, wall time and commit stamp, the total, and the machine."""
    runs = {}
    for r in rows:
        runs.setdefault(r["notebook"], (r["budget"], r["runtime_s"], r["git_commit"]))
    total = sum(t for _, t, _ in runs.values() if _number(t))
    lines = ["| notebook | budget | wall time (s) | code commit |", "|---|---|---|---|"]
    lines += [f"| {nb} | {b} | {_fmt(t)} | {c} |" for nb, (b, t, c) in runs.items()]
    lines += [f"| total | | {total:.0f} ({total / 60:.0f} min) | |"]
    env_path = root / "environment.json"
    if env_path.exists():
        env = json.loads(env_path.read_text())
        lines += ["", f"Machine (`environment.json`): {env.get('cpu')}, {env.get('cores')} cores, "
                  f"{env.get('memory_gib')} GiB, {env.get('os')}, "
                  f"Python {env.get('python')}."]
    return lines


def _table(rows: list[dict], verdicts: bool) -> list[str]:
    sign = {"upper": "< ", "lower": "> ", None: ""}
    head = "| notebook | quantity | paper | reproduced [95% interval] | difference |" + (" verdict (rule) |" * verdicts)
    lines = [head, "|---|---|---|---|---|" + ("---|" if verdicts else "")]
    for r in rows:
        line = (f"| {r['notebook']} | {r['label']} (`{r['key']}`) | {sign[r['bound']]}{_fmt(r['paper'])} "
                f"| {value_text(r)} | {_fmt(r['difference'])} |")
        judged = f"{r['verdict']} ({r['rule']})" if r["rule"] and r["verdict"] != "no interval" else r["verdict"]
        lines.append(line + (f" {judged} |" if verdicts else ""))
    return lines


def _csv_text(rows: list[dict]) -> str:
    buf = io.StringIO()
    cols = ["notebook", "key", "kind", "label", "paper", "reproduced", "ci95_lo", "ci95_hi", "difference", "verdict",
            "rule"]
    writer = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows({**r, "ci95_lo": (r["ci95"] or [None])[0], "ci95_hi": (r["ci95"] or [None, None])[1]}
                     for r in rows)
    return buf.getvalue()


def _summary_text(rows: list[dict], root: Path) -> str:
    lines = ["# Paper vs reproduced, row by row", "",
             "Built from `*/metrics.json` by `python -m peg_utils.repro summary`; the claim-level verdicts are in "
             "`claims.md`. " + VERDICT_RULE, "", "## Wall time", ""]
    lines += runtime_table(rows, root)
    for title, kind, verdicts in (("Results", "result", True),
                                  ("Setup rows (design constants, equal by construction: no verdict)", "setup", False),
                                  ("Simulated rows (invented data: no verdict)", "simulated", False)):
        chosen = [r for r in rows if r["kind"] == kind]
        if chosen:
            lines += ["", f"## {title}", ""] + _table(chosen, verdicts)
    return "\n".join(lines) + "\n"


def build_summary(root: Path | None = None, readme: Path | None = None) -> list[Path]:
    """Write ``summary.md``, ``summary.csv`` and ``claims.md`` under the results root (and, given
    ``readme``, its generated block) from the metrics files, all together or none: every metrics file
    is read and checked, and every text built, before the first file is replaced (`io.replace_files`).
    Returns the paths written, in that order."""
    from .claims import claims_text

    root = Path(root) if root else results_dir()
    rows = summary_rows(root)  # raises MetricsError, naming the file, before anything is written
    claims = claims_text(rows)
    texts = {root / "summary.md": _summary_text(rows, root), root / "summary.csv": _csv_text(rows),
             root / "claims.md": claims}
    if readme is not None:
        texts[Path(readme)] = readme_text(Path(readme).read_text(), claims, rows, root, readme)
    return replace_files(texts)


README_START, README_END = "<!-- summary:start -->", "<!-- summary:end -->"


def readme_text(text: str, claims: str, rows: list[dict], root: Path, name="README.md") -> str:
    """``text`` (a README) with the block between the summary markers replaced by the claims table
    (``claims``, the text of claims.md) and the wall-time table: a function of the results only, so a
    run that changed no metrics leaves the README unchanged."""
    if text.count(README_START) != 1 or text.count(README_END) != 1:
        raise ValueError(f"{name} needs exactly one {README_START} ... {README_END} block")
    head, rest = text.split(README_START)
    tail = rest.split(README_END)[1]
    body = "\n".join([README_START, "<!-- generated by `python -m peg_utils.repro summary --readme` from results/ -->",
                      claims.split("\n", 2)[2].strip(), "",  # without the title line
                      "Wall time per notebook at the full budget (every row, with its verdict, is in "
                      "[`results/summary.md`](results/summary.md)):", "", *runtime_table(rows, root), ""])
    return head + body + README_END + tail
