"""Prose is data: what a notebook's markdown states as a result must come from that notebook's outputs.

Two checks on the committed notebooks, each able to fail (see the planted tests at the end):

* **Numbers.** Every number typed in a markdown cell (integers included) must appear as a number in the
  same notebook's outputs (stream text, text/plain, text/markdown and text/html of its code cells, which
  includes the Markdown that cells generate from their results), or lie inside a phrase of `ALLOWED`
  (a design constant, a setting, a definition, each with its reason). A result typed by hand that has
  gone stale then fails here, unless its stale value happens to be printed somewhere else in the notebook:
  the check compares bags of numbers, so it is strong for distinctive values (0.724, 34.558) and weak for
  small integers, which most outputs contain.
* **Findings.** Every word that states a finding (`FINDING`: never, always, every, none, does not depend
  on, higher / lower / better / worse than, ...) must sit in a sentence that a cell generated (the same
  sentence appears in the outputs) or inside a phrase of `ALLOWED` whose truth is a design statement.

What is not a number as data is left out by the tokenizer, not by the allow-list (`NOT_DATA`,
`list_markers`): code in backticks, file names and paths, URLs, references (Sec. 4.1, sections 6 and 7,
App. 2, Alg. 1, eq. 2, Fig. 3b, notebook 02), a heading's section number (## 4.), an ordered list's item
number, a year after a capitalised word or "et al." (Ziebart 2008, CoRL 2020, Gao et al. 2014), version
strings (v0.3, 1.2.3), and digits inside a word or a symbol (phi1, φ_2, x1, MiR100, D4PG, 01_gridworld).
A unit written on the number is read with it (15ms is 15, 2D is 2).

How numbers compare: by value, unsigned (a minus or hyphen is not part of the number, as "1-5" is a range):
"0.80" = "0.8" = "80%" (a percentage stands for both 80 and 0.8, on either side), "5,000" = 5000,
".172" = 0.172, "3e6" = 3000000, "10⁻⁴" = 0.0001, "3^3" = 27, "5x5" is 5 and 5, "1..5" is 1 and 5.
No rounding: "0.76" does not match an output's "0.762".
"""

import copy
import html
import json
import re
from dataclasses import dataclass
from decimal import Decimal
from functools import cache
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))

# ----------------------------------------------------------------------------------------------------------
# Allow-lists. A key is a phrase copied from a markdown cell (whitespace may differ): the numbers and finding
# words inside any occurrence of it in that notebook's markdown are accepted, for the reason given. A phrase
# that is a bare number accepts that number everywhere in the notebook.

DESIGN = "the method as designed or reconstructed here, not a measured result"
DESCRIBES = "says what a table or figure shows, not what it finds"
MATHS = "follows from the definitions, whatever the data"

ALLOWED: dict[str, dict[str, str]] = {
    "01_gridworld.ipynb": {
        "identically for every method": DESIGN,
        "constant T_goal on every trace": MATHS + " (the robustness of F(t ≤ T_goal))",
        "0 if never visited": DESIGN + " (LfD-STL's reward rule)",
        "every demonstration treated as expert": DESIGN + " (what IRL assumes)",
        "the scale is the same on every\ngrid": MATHS + " (one tanh scale of 1 cell)",
        "feature matching is never reached": MATHS + " (no reward matches proportions no policy has)",
        "A fit has converged when every entry": DESIGN + " (the convergence criterion)",
        "lists every IRL fit of this notebook": DESCRIBES,
        "the same for every reward function": DESIGN,
        "Paid on every entry": DESIGN + " (the alternative the reward update rules out)",
        "for every method alike": DESIGN,
        "So every table below has two controls": DESCRIBES,
        "and every method **without terminal values**": DESIGN,
        '"> 128" if none does': DESIGN + " (the decision rule)",
        "runs every job of the notebook": DESCRIBES,
        "Every method on the first m demonstrations": DESIGN,
        "Every number below is formatted from the results": DESCRIBES + " (the next cell generates them)",
        "every size": DESIGN + " (the paper's p = 0.2 number is compared with each grid size)",
        "runs every method at m = 2": DESIGN,
        "a control without any demonstration is run beside every table": DESIGN,
        "and every method is also run without it": DESIGN,
        "Below: every layout's obstacle count": DESCRIBES,
        "Every result at p = 0.2 is over": DESIGN + " (what each result averages over)",
    },
    "02_car2d.ipynb": {
        "8 demonstrations (6 good, 2 bad)": "the paper's demonstration set, rebuilt as designed",
        "all 8 demonstrations": "the demonstration set (design)",
        "N(s, 0.03² I)": "the noise of LfD-STL's state spreading (reconstructed setting)",
        "(75% of top speed": "φ4's reference speed, a design choice",
        "within 300 steps": "the episode horizon (setting)",
        "seeds 10,000 + k": "evaluation seeds (setting)",
        "seeds 20,000 + k": "learning-curve seeds (setting)",
        "trained 300,000 steps per run": "the archived first run's budget (history, its file is named)",
        "v = x′ = 2.5": "the state at which the reward map is drawn (setting)",
        "with every seed's first 10 evaluation paths": DESCRIBES,
        "actually paid at every step": DESCRIBES,
    },
    "03_mir_navigation.ipynb": {
        "3e6 PPO steps per agent": "the paper's training budget, `mir.budgets.CONFIGS['paper']` (a setting)",
        "runs the paper's 3e6 steps": "the paper's training budget, `mir.budgets.CONFIGS['paper']` (a setting)",
        "5.7 m × 7.7 m room": "robo-gym's room (the env's design)",
        "16": "the 16 lidar beams the agent observes (robo-gym's observation)",
        "(20-D)": "the observation's size (design)",
        "30 demonstrations": "the paper's demonstration set, rebuilt as designed (15 + 15)",
        "MLP 2 × 512": "the paper's reward network (setting)",
        "100 test layouts": "the evaluation's size (setting)",
        "over 100 trials": "the paper's evaluation size",
        "95%": "the intervals' confidence level (design)",
        "(256-256, lr 5e-4, batch 256, γ 0.99, noise 0.3, n-step 5)": "the paper's hyperparameter table (settings)",
        "10 Hz": "the env's control rate (design)",
        "≥ 10,000": "our speed target (design)",
        "with 10 checkpoints": "the demonstration checkpoints (setting)",
        "500-step": "the episode horizon (robo-gym's setting)",
        "dt = 0.1 s": "the signals' time step (setting)",
        "1012 beams": "the scanners' beam count (robo-gym's geometry)",
        "0.40 m": "robo-gym's second collision test (design)",
        "ε = 0.1": "PeGLearn's threshold (setting)",
        "20 fixed curve layouts": "the learning-curve layouts (setting)",
        "today's minus 0.10": "the pilots' tolerance PILOT_TOL (decision rule)",
        "k = 20 samples N(s, 0.03² I)": "LfD-STL's state spreading as reconstructed (setting)",
        "seeds 50,000 + k": "test-layout seeds (setting)",
        "20 other layouts (seeds 60,000 + k)": "learning-curve seeds (setting)",
        "58 × 78 grid": "the reward map's resolution (setting)",
        "+100 at the goal and −200 at a collision": "robo-gym's expert reward (design)",
        "every per-seed value is in": DESCRIBES,
        "Every finished run is saved": DESIGN + " (run records)",
        "every test episode's outcome, its learning curve": DESCRIBES + " (a run record's content)",
        "cannot see every collision: the corner rule fires near a cube that none of them":
            MATHS + " (the geometry of the 16 beams and the corner rule)",
        "on every demonstration), so no collision can be rated safe":
            DESIGN + " (φ_s reads the env's own collision tests; tests/experiments/mir/ checks it)",
        "the same for every demonstration, and what": DESCRIBES,
        "for every run (seeds": DESIGN,
        "at 10 checkpoints of every run": DESIGN,
        "Every test episode's outcome": DESCRIBES,
        "every number below is computed": DESCRIBES,
        "the package's one rule for every\nresult": DESIGN + " (the verdict rule)",
        "changed by less than 0.05 over the last 30% of training": DESIGN + " (the budget rule)",
        "heading +y at every (x, y)": DESCRIBES,
        "better than both controls": DESIGN + " (the decision rule of the control)",
        "paid every\ntermination": "the previous version's rule (history)",
    },
    "04_driving_survey.ipynb": {
        "60 at": "the fast budget's number of studies (setting; the committed run is at full)",
        "10 Hz": "the simulator's control rate (design)",
        "agrees with people better than the other two": DESIGN + " (the hypothesis the ANOVA tests)",
        "0 if the flag never rises": MATHS + " (the robustness of G(safety_flag <= 0))",
        "every spec about equally met": DESIGN + " (batch 3's designed style; its graph has no edges)",
        "65 mph": "the speed limit in the paper's unit (29.0576 m/s is printed)",
        "on every spec": MATHS + " (each spec's scale is its unit of violation)",
        "validates every field": DESIGN + " (load_survey's contract, tested in tests/)",
        "for every participant a uniform draw": DESIGN + " (the random agent)",
        "weak orders 13": MATHS + " (the number of weak orders of 3 items)",
        "1 = every spec differs": MATHS + " (the normalised Hamming distance)",
        "438": "146 kept x 3 agents, the design's number of scores",
        "independent of the videos": DESIGN + " (the null model)",
        "Read every row": DESCRIBES,
    },
    "05_jigsaws.ipynb": {
        "1,000 bootstrap resamples": "the fast budget's resamples (setting; the committed run is at full)",
        "24 bootstraps": "12 groups x 2 (trial and surgeon) bootstraps (design)",
        "every local graph is the same for any eps in [0, 1]": MATHS + " (integer ratings; checked on the toy)",
        "(and every eps <= 1/39, identically) keeps every non-zero mean difference": MATHS,
        "tolerance of 1e-9": "learn_graph's tie tolerance (a setting of the method)",
        "GRS total (6-30)": MATHS + " (six criteria rated 1-5)",
        "every implied edge": MATHS + " (at eps = 0 the graph is the transitive order of the means)",
        "for every task and group": DESCRIBES,
        "The figure shows every pair": DESCRIBES,
        "a table lists every edge": DESCRIBES,
        "Knot Tying, every edge of the paper's graphs": DESCRIBES,
        "of reproducing every paper edge": DESCRIBES,
        "Every number below is computed in the cell that writes it": DESCRIBES + " (the next cell generates them)",
    },
    "06_your_own_scores.ipynb": {
        "8 demonstrations x 3 raters": "the example file's shape (its README; 24 rows are printed)",
        "u was rated better than v": MATHS + " (what an edge means)",
        "keeps every rater's preferences": MATHS + " (integer ratings)",
        "80-95%": "the guidance's band of bootstrap frequencies (design)",
        "covers every pair of criteria": DESCRIBES,
    },
}

# ----------------------------------------------------------------------------------------------------------
# Reading a notebook

@cache
def _load(path: Path) -> tuple:
    return tuple(json.loads(path.read_text(encoding="utf-8"))["cells"])


def output_texts(cells) -> list[str]:
    """The text of every output of the code cells: streams and text/* data (HTML as its text; a
    matplotlib figure's "<Figure size 640x480 ...>" is left out, its numbers are no result)."""
    texts = []
    for cell in cells:
        for out in cell.get("outputs", []):
            if "text" in out:
                texts.append("".join(out["text"]))
            for kind, value in out.get("data", {}).items():
                value = "".join(value)
                if kind == "text/html":
                    value = html.unescape(re.sub(r"<[^>]*>", " ", value))
                if kind.startswith("text/") and not (kind == "text/plain" and value.startswith("<Figure size")):
                    texts.append(value)
    return texts


# ----------------------------------------------------------------------------------------------------------
# The tokenizer

NUMBER = re.compile(r"""
    (?:(?<![\w.,])|(?<=\d[x×]))                  # not inside a word or a number (but the second 5 of 5x5)
    (?P<mantissa>\d{1,3}(?:,\d{3})+(?!\d)        # 5,000
               |\d+(?:\.\d+)?|\.\d+)             # 12, 0.80, .172
    (?:[eE](?P<exp>[-+]?\d+)                     # 3e6, 1e-9
      |(?P<sup>[⁻⁺]?[⁰¹²³⁴⁵⁶⁷⁸⁹]+)               # 10⁻⁴, 0.03²
      |\^(?P<pow>\d+))?                          # 3^3
    (?P<pct>\s?%)?
    (?![_\d]|\.\d)                               # not an identifier (01_gridworld); a unit may follow (15ms)
""", re.X)
SUPERSCRIPT = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺", "0123456789-+")


def number_values(match) -> frozenset:
    """The values a NUMBER match stands for: one, or two for a percentage (80% is 80 and 0.8)."""
    value = Decimal(match["mantissa"].replace(",", ""))
    if match["exp"]:
        value = value.scaleb(int(match["exp"]))
    if match["sup"]:
        value = value ** int(match["sup"].translate(SUPERSCRIPT))
    if match["pow"]:
        value = value ** int(match["pow"])
    return frozenset({value, value / 100} if match["pct"] else {value})


_REF_NUMBER = r"\d+(?:\.\d+)*[a-z]?\b"
REFERENCE = (rf"\b(?:Sec|[Ss]ection|App|Alg|Algorithm|[Ee]q|[Ee]quation|Fig|Figure|Table|[Nn]otebook)\.?\s*"
             rf"{_REF_NUMBER}"
             rf"(?:\s*[–-]\s*{_REF_NUMBER})?"    # one reference, or a range: Sec. 4.1, eq. 2-3
             rf"|\b(?:Secs|[Ss]ections|Algs|[Ee]qs|Figs|Figures|Tables|[Nn]otebooks)\.?\s*{_REF_NUMBER}"
             rf"(?:(?:\s*,\s*|\s+and\s+|\s+or\s+|\s*[–-]\s*){_REF_NUMBER})*")  # a list: sections 6 and 7
#: Spans of markdown whose digits are not numbers as data, each blanked before numbers are read (an
#: ordered list's item number is the one more rule, in `list_markers`).
NOT_DATA = {
    "code in backticks": r"```.*?```|`[^`\n]*`",
    "URL": r"https?://\S+",
    "file name or path": r"\S*[A-Za-z_]/[\w.]\S*|\S*\.(?:md|csv|json|ipynb|py|png|txt|toml|yaml)\b\S*",
    "section, appendix, algorithm, equation, figure, table or notebook reference": REFERENCE,
    "heading's section number": r"(?m:^)#+\s*\d+[a-z]?\.?",
    "year after a capitalised word or et al. (a citation)":
        r"(?<=[A-Z]\w)\w*,?\s+\(?(?:19|20)\d\d\b|(?<=al\.)\s+\(?(?:19|20)\d\d\b",
    "version string": r"\bv\d+(?:\.\d+)+\b|\b\d+\.\d+\.\d+(?:\.\d+)*\b",
}
NOT_DATA_RE = re.compile("|".join(f"(?:{rx})" for rx in NOT_DATA.values()), re.S)


def blank(text: str, pattern: re.Pattern) -> str:
    """`text` with every match of `pattern` replaced by spaces, so that offsets stay those of the source."""
    return pattern.sub(lambda m: re.sub(r"\S", " ", m.group()), text)


def numbers(text: str) -> list[tuple[int, int, frozenset]]:
    """(start, end, values) of every number token; ".." and "…" separate a range's ends (1..5)."""
    text = text.replace("..", "  ").replace("…", " ")
    return [(m.start(), m.end(), number_values(m)) for m in NUMBER.finditer(text)]


LIST_ITEM = re.compile(r"^[ \t]*(\d+)\.[ \t]", re.M)


def list_markers(markdown: str) -> set[int]:
    """Start offsets of ordered-list item numbers ("1. **Reward update**"). As in CommonMark, a line that
    starts with "8. " continues a paragraph unless it is item 1, follows a blank line or follows a list."""
    starts, lines = set(), markdown.split("\n")
    offset, previous = 0, ""
    for line in lines:
        m = LIST_ITEM.match(line)
        if m and (m.group(1) == "1" or not previous.strip() or previous[:1].isspace() or LIST_ITEM.match(previous)):
            starts.add(offset + m.start(1))
        offset, previous = offset + len(line) + 1, line
    return starts


def prose_numbers(markdown: str) -> list[tuple[int, int, frozenset]]:
    """The numbers of a markdown cell that are meant as data (NOT_DATA blanked, list markers left out), at
    source offsets."""
    markers = list_markers(markdown)
    return [n for n in numbers(blank(markdown, NOT_DATA_RE)) if n[0] not in markers]


FINDING = re.compile(r"\b(?:never|always|every|none|(?:does|do|did) not depend|independent of"
                     r"|(?:higher|lower|better|worse) than)\b", re.I)
CODE = re.compile(NOT_DATA["code in backticks"], re.S)
SENTENCE_END = re.compile(r"(?<!\be\.g)(?<!\bi\.e)(?<!\bvs)(?<!\bal)(?<!\bApp)(?<!\bSec)(?<!\bAlg)(?<!\beq)"
                          r"[.!?](?=\s+[*_\"“(]*[A-Z])|\n\s*\n|\n(?=\s*(?:[*-]|#|\d+\.)\s)")


def findings(markdown: str) -> list[tuple[int, int, str]]:
    """(start, end, sentence) of every finding word outside code, with the sentence it stands in."""
    text = blank(markdown, CODE)
    ends = [0, *(m.end() for m in SENTENCE_END.finditer(text)), len(text)]
    out = []
    for m in FINDING.finditer(text):
        start = max(e for e in ends if e <= m.start())
        end = min(e for e in ends if e >= m.end())
        out.append((m.start(), m.end(), text[start:end]))
    return out


def _flat(text: str) -> str:
    """Text compared as prose: markdown emphasis dropped, whitespace collapsed."""
    return " ".join(re.sub(r"[*_]", "", text).split())


# ----------------------------------------------------------------------------------------------------------
# The check

@dataclass(frozen=True)
class Item:
    cell: int
    kind: str       # "number" or "finding"
    text: str       # the number or the finding word as typed
    context: str
    ok: bool        # found in the outputs (a number) or in a generated sentence (a finding)
    phrase: str | None = None  # the ALLOWED phrase it lies in

    def __str__(self):
        return f"cell {self.cell}, {self.kind} {self.text!r}: …{' '.join(self.context.split())}…"


def phrase_pattern(phrase: str) -> re.Pattern:
    """An allow-list phrase as a regex: any whitespace between its words, not part of a longer word."""
    words = r"\s+".join(re.escape(w) for w in phrase.split())
    return re.compile((r"(?<!\w)" if phrase[0].isalnum() else "") + words + (r"(?!\w)" if phrase[-1].isalnum() else ""))


def items(cells, phrases=()) -> list[Item]:
    """Every number and finding word of the markdown cells, whether the outputs back it, and the first of
    `phrases` (allow-list keys) whose occurrence in the cell contains it."""
    outputs = output_texts(cells)
    known = frozenset().union(*(v for t in outputs for *_, v in numbers(t)))
    generated = _flat("\n".join(outputs))
    patterns = [(p, phrase_pattern(p)) for p in phrases]
    found = []
    for k, cell in enumerate(cells):
        if cell["cell_type"] != "markdown":
            continue
        src = "".join(cell["source"])
        spans = [(p, m.start(), m.end()) for p, rx in patterns for m in rx.finditer(src)]

        def covering(a, b, spans=spans):
            return next((p for p, s, e in spans if s <= a and b <= e), None)

        for a, b, values in prose_numbers(src):
            found.append(Item(k, "number", src[a:b], src[max(0, a - 40):b + 30], bool(values & known), covering(a, b)))
        for a, b, sentence in findings(src):
            found.append(Item(k, "finding", src[a:b], sentence, _flat(sentence) in generated, covering(a, b)))
    return found


def check(name: str, cells) -> list[Item]:
    """The failing items of one notebook: typed, not in its outputs, not in an ALLOWED phrase."""
    allowed = ALLOWED.get(name, {})
    return [i for i in items(cells, list(allowed)) if not i.ok and i.phrase not in allowed]


# ----------------------------------------------------------------------------------------------------------
# Tests on the committed notebooks

@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_markdown_numbers_and_findings_come_from_the_outputs(path):
    """A number or a finding typed in markdown is an output of this notebook or a listed design statement."""
    failing = check(path.name, _load(path))
    assert [str(i) for i in failing] == [], (
        "typed in markdown, yet no output of the notebook holds the number or generated the sentence: reword it "
        "so that a cell prints it, or list a design statement in ALLOWED with its reason")


def test_allow_lists_name_notebooks_and_phrases_that_exist():
    """Every ALLOWED phrase occurs in its notebook's markdown around a number or a finding word (a reworded
    cell leaves no dead entry)."""
    names = {p.name: p for p in NOTEBOOKS}
    assert set(ALLOWED) <= set(names)
    for name, phrases in ALLOWED.items():
        used = {i.phrase for i in items(_load(names[name]), list(phrases))}
        assert [p for p in phrases if p not in used] == [], f"{name}: phrases that cover nothing"


# ----------------------------------------------------------------------------------------------------------
# The tokenizer's rules, on examples

@pytest.mark.parametrize("markdown, expected", [
    ("success 0.80 vs 0.81 at p = .172", ["0.80", "0.81", ".172"]),
    ("5x5, 8x8 and 15x15 cells; 2x episodes", ["5", "5", "8", "8", "15", "15", "2"]),
    ("over 5,000 studies, 80% and 5 %", ["5,000", "80%", "5 %"]),
    ("k = 1..4 and m = 2 … 128; 27 = 3^3", ["1", "4", "2", "128", "27", "3^3"]),
    ("below 10⁻⁴, tolerance 1e-9, 3e6 steps, N(s, 0.03² I)", ["10⁻⁴", "1e-9", "3e6", "0.03²"]),
    ("φ1 = G(d_obs ≥ 1), phi_2, x1, MiR100, D4PG, H1/H2, 01_gridworld", ["1"]),
    ("a unit may follow: 15ms, a 2D car, item 3b", ["15", "2", "3"]),
    ("Sec. 4.1, section 4, sections 6 and 7, App. 2, Alg. 1, eq. 2, Fig. 3b, notebook 02", []),
    ("Sec. 4.1 and 80% success; section 5, 8 demonstrations", ["80%", "8"]),
    ("`results/01_gridworld/metrics.json`, data/demos/grid/README.md, `k = 20`, https://x.org/2022", []),
    ("## 4. Double Q-learning (8x8)\n1. **Reward update** 3 cells\n   more\n2. **Termination**", ["8", "8", "3"]),
    ("a sentence wrapped with m =\n8. Next sentence", ["8"]),
    ("(Ziebart 2008), CoRL 2020, Gao et al. 2014; seed 2022", ["2022"]),
    ("rtamt v0.3 and version 1.2.3", []),
])
def test_the_tokenizer_reads_numbers_as_data_only(markdown, expected):
    assert [markdown[a:b] for a, b, _ in prose_numbers(markdown)] == expected


def test_numbers_compare_by_value():
    (_, _, a), (_, _, b), (_, _, c), (_, _, d) = numbers("0.80 0.8 80% 5,000")
    assert a == b and a <= c and Decimal(80) in c and d == {Decimal(5000)}
    assert numbers("0.76")[0][2].isdisjoint(numbers("0.762")[0][2]), "no rounding"


def test_findings_are_read_in_sentences_outside_code():
    text = "The map is drawn. PeGLearn never loses on 5x5. And `always(x)` is a formula."
    assert [(text[a:b], s.strip()) for a, b, s in findings(text)] == [("never", "PeGLearn never loses on 5x5.")]


# ----------------------------------------------------------------------------------------------------------
# Controls that can fail: a wrong number and a finding sentence planted in a copy of a real notebook

def _path(name):
    return next(p for p in NOTEBOOKS if p.name == name)


def _planted(name, old, new):
    """A copy of notebook `name`'s cells in which the one markdown cell holding `old` has `new` instead."""
    cells = copy.deepcopy(list(_load(_path(name))))
    hits = [c for c in cells if c["cell_type"] == "markdown" and old in "".join(c["source"])]
    assert len(hits) == 1, f"{old!r} should be in one markdown cell of {name}"
    hits[0]["source"] = "".join(hits[0]["source"]).replace(old, new)
    return cells


def test_a_stale_number_planted_in_markdown_is_caught():
    """05's group sizes, 8-39 trials, typed as if a run had given 41: no output holds 41, so the check
    reports exactly that number."""
    name = "05_jigsaws.ipynb"
    assert Decimal(41) not in frozenset().union(*(v for t in output_texts(_load(_path(name))) for *_, v in numbers(t)))
    failing = check(name, _planted(name, "8-39 trials", "8-41 trials"))
    assert [(i.cell, i.kind, i.text) for i in failing] == [(17, "number", "41")]


def test_a_finding_sentence_planted_in_markdown_is_caught():
    """A finding typed into a markdown cell fails, also when it extends an allowed phrase; a line a cell
    printed, copied into markdown, passes."""
    name = "04_driving_survey.ipynb"
    planted = _planted(name, "shows little.", "shows little (PH is never higher than KH).")
    assert [(i.kind, i.text) for i in check(name, planted)] == [("finding", "never"), ("finding", "higher than")]
    planted = _planted(name, "validates every field", "validates every field and always")
    assert [(i.kind, i.text) for i in check(name, planted)] == [("finding", "always")]
    printed = next(line for t in output_texts(_load(_path(name))) for line in t.splitlines() if FINDING.search(line))
    planted = _planted(name, "## 8. Paper vs reproduced\n", f"## 8. Paper vs reproduced\n\n{printed}\n")
    assert check(name, planted) == []
