"""Loader for the JIGSAWS skill-rating files ``meta_file_<Task>.txt`` (paper App. "JIGSAWS").

JIGSAWS (Gao et al., M2CAI 2014) is licensed by JHU and is not redistributed with this package;
see ``data/jigsaws_ratings/README.md``. One line per trial::

    Suturing_C003 <tab><tab> I <tab> 19 <tab><tab> 3 <tab> 3 <tab> 3 <tab> 4 <tab> 3 <tab> 3

(an invented row): trial name, self-proclaimed skill (E/I/N), GRS total, then the six modified-OSATS
elements (1-5): respect for tissue (TR), suture/needle handling (SNH), time and motion (TM), flow of
operation (FO), overall performance (P), quality of final product (Q). The release uses tabs with
two empty fields and CRLF line ends; this loader splits on any whitespace, so tabs, spaces, LF or
CRLF and blank lines are all accepted. Lines starting with ``#`` are comments (the release has
none; the synthetic sample marks itself with one). Release layouts:
``<root>/<Task>/meta_file_<Task>.txt`` or flat ``<root>/meta_file_<Task>.txt``.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from peg_utils.io import atomic_write, refuse_overwrite

TASKS = ("Knot_Tying", "Needle_Passing", "Suturing")
CRITERIA = ("TR", "SNH", "TM", "FO", "P", "Q")
SKILLS = {"E": "expert (>100 h)", "I": "intermediate (10-100 h)", "N": "novice (<10 h)"}
COLUMNS = ("trial", "task", "surgeon", "trial_no", "skill", "grs_total", *CRITERIA)
SCORE_RANGE = (1, 5)
#: Prefix of the synthetic sample's file names; real files never carry it.
SYNTHETIC_PREFIX = "SYNTHETIC_"
#: The marker a synthetic file's comment header carries (sets ``df.attrs["synthetic"]``).
SYNTHETIC_MARK = "SYNTHETIC"
REPO_DATA = Path(__file__).resolve().parents[3] / "data" / "jigsaws_ratings"
#: Trials per task in the release's meta files; a real file with another count was cut or edited.
RELEASE_TRIALS = {"Knot_Tying": 36, "Needle_Passing": 28, "Suturing": 39}

_TRIAL = re.compile(r"^(?P<task>[A-Za-z]+(?:_[A-Za-z]+)*)_(?P<surgeon>[A-Z])(?P<trial_no>\d{3})$")
_INT = re.compile(r"^[+-]?\d+$")
_N_FIELDS = 3 + len(CRITERIA)


def _parse_line(tokens: list[str], where: str) -> dict:
    if len(tokens) != _N_FIELDS:
        raise ValueError(f"{where}: wrong field count: expected {_N_FIELDS} whitespace-separated fields "
                         f"(trial, skill, GRS total, {', '.join(CRITERIA)}), got {len(tokens)}")
    name, skill, total, *scores = tokens
    match = _TRIAL.match(name)
    if match is None:
        raise ValueError(f"{where}: trial name {name!r} is not <Task>_<surgeon letter><3 digits>")
    if skill not in SKILLS:
        raise ValueError(f"{where}: unknown skill letter {skill!r} (expected one of {'/'.join(SKILLS)})")
    for label, tok in zip(("GRS total", *CRITERIA), (total, *scores)):
        if not _INT.match(tok):
            raise ValueError(f"{where}: {label} {tok!r} is not an integer")
    values = [int(s) for s in scores]
    lo, hi = SCORE_RANGE
    for label, v in zip(CRITERIA, values):
        if not lo <= v <= hi:
            raise ValueError(f"{where}: {label} = {v} is outside the Likert range {lo}-{hi}")
    if int(total) != sum(values):
        raise ValueError(f"{where}: GRS total {total} != {sum(values)}, the sum of the six elements")
    return {"trial": name, "task": match["task"], "surgeon": match["surgeon"],
            "trial_no": int(match["trial_no"]), "skill": skill, "grs_total": int(total),
            **dict(zip(CRITERIA, values))}


def load_meta_file(path) -> pd.DataFrame:
    """Read one ``meta_file_<Task>.txt`` into a DataFrame, validating every line.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    DataFrame
        Columns trial, task, surgeon, trial_no, skill, grs_total, TR, SNH, TM, FO, P, Q (one row
        per trial, file order); ``attrs["source"]`` is the path and ``attrs["synthetic"]`` is True
        when a ``#`` comment line carries the word SYNTHETIC.

    Raises
    ------
    ValueError
        Naming the file and line: wrong field count, bad trial name, non-integer or out-of-range
        score, unknown skill letter, duplicated trial, GRS total not the sum of the elements; or
        a file that is not UTF-8 text or has no data rows.
    """
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a UTF-8 text file ({exc})") from None
    rows, seen, synthetic = [], {}, False
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            synthetic |= SYNTHETIC_MARK in stripped
            continue
        row = _parse_line(stripped.split(), f"{path}: line {lineno}")
        if row["trial"] in seen:
            raise ValueError(f"{path}: line {lineno}: duplicated trial {row['trial']!r} "
                             f"(first on line {seen[row['trial']]})")
        seen[row["trial"]] = lineno
        rows.append(row)
    if not rows:
        raise ValueError(f"{path}: no data rows")
    df = pd.DataFrame(rows, columns=list(COLUMNS))
    df.attrs.update(source=str(path), synthetic=synthetic)
    return df


def _candidates(root: Path, task: str, synthetic: bool) -> list[Path]:
    name = f"{SYNTHETIC_PREFIX if synthetic else ''}meta_file_{task}.txt"
    return [root / task / name, root / name]


def find_meta_files(root, synthetic: bool = False) -> dict[str, Path]:
    """The meta files under ``root`` by task (nested ``<Task>/`` layout first, then flat).

    ``synthetic=False`` finds only release-named files ``meta_file_<Task>.txt``; ``True`` only
    the sample's ``SYNTHETIC_meta_file_<Task>.txt``. Tasks without a file are left out.
    """
    root = Path(root)
    found = {}
    for task in TASKS:
        hits = [p for p in _candidates(root, task, synthetic) if p.is_file()]
        if hits:
            found[task] = hits[0]
    return found


def load_task(root, task: str, synthetic: bool = False, allow_subset: bool = False) -> pd.DataFrame:
    """Load the ratings of one task from a release folder (see `find_meta_files`).

    A real file must hold the release's `RELEASE_TRIALS` trials: a file cut at a line boundary
    parses cleanly, so the count is the only sign. ``allow_subset=True`` accepts fewer (or more).

    Raises
    ------
    ValueError
        Unknown task, no file for it under root, rows whose trial names belong to another task,
        or a trial count other than the release's without ``allow_subset``.
    """
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {TASKS}")
    path = find_meta_files(root, synthetic).get(task)
    if path is None:
        tried = ", ".join(str(p) for p in _candidates(Path(root), task, synthetic))
        raise ValueError(f"no ratings file for {task}: tried {tried}")
    df = load_meta_file(path)
    wrong = df.loc[df["task"] != task, "trial"]
    if len(wrong):
        raise ValueError(f"{path}: trials of another task in the {task} file, e.g. {wrong.iloc[0]!r}")
    if not synthetic and len(df) != RELEASE_TRIALS[task] and not allow_subset:
        raise ValueError(f"{path}: {len(df)} trials, the JIGSAWS release has {RELEASE_TRIALS[task]} for {task} "
                         "(a cut or edited file?); pass allow_subset=True to analyse a subset")
    return df


def format_meta_file(df: pd.DataFrame, header: str | None = None) -> str:
    """The release's text for a ratings table: tab layout with two empty fields, CRLF, and a
    trailing empty line; ``header`` (optional) becomes a leading ``#`` comment line."""
    lines = [f"# {header}"] if header else []
    for r in df.itertuples(index=False):
        scores = "\t".join(str(int(getattr(r, c))) for c in CRITERIA)
        lines.append(f"{r.trial}\t\t{r.skill}\t{int(r.grs_total)}\t\t{scores}")
    return "\r\n".join(lines) + "\r\n\r\n"


def write_meta_file(df: pd.DataFrame, path, header: str | None = None, overwrite: bool = False) -> Path:
    """Write `format_meta_file(df, header)` to ``path`` atomically (a failed write leaves the old file
    whole); refuses to replace a file unless overwrite."""
    path = Path(path)
    refuse_overwrite([path], overwrite, "pass overwrite=True (or --force) to replace it")
    return atomic_write(path, format_meta_file(df, header).encode("utf-8"))


@dataclass(frozen=True)
class DataSource:
    """Where the notebook's ratings come from: ``kind`` is "JIGSAWS_DIR", "repository" or "synthetic"."""

    kind: str
    root: Path
    files: dict
    allow_subset: bool = False

    @property
    def synthetic(self) -> bool:
        return self.kind == "synthetic"

    def banner(self) -> str:
        """A loud, multi-line statement of the data source for notebook output."""
        counts = {t: len(self.load(t)) for t in self.files}
        subset = not self.synthetic and any(counts[t] != RELEASE_TRIALS[t] for t in counts)
        what = ("SYNTHETIC SAMPLE - NOT THE REAL JIGSAWS RATINGS; results below do not reproduce the "
                "paper (set JIGSAWS_DIR to the real release, see data/jigsaws_ratings/README.md)"
                if self.synthetic else f"REAL JIGSAWS ratings (found via {self.kind})"
                + (" - SUBSET of the release" if subset else ""))
        bar = "=" * 78
        files = "\n".join(f"  {t}: {p.name}, {counts[t]} trials"
                          + (f" of the release's {RELEASE_TRIALS[t]}" if subset else "") for t, p in self.files.items())
        return f"{bar}\nDATA SOURCE: {what}\n  folder: {self.root}\n{files}\n{bar}"

    def load(self, task: str) -> pd.DataFrame:
        return load_task(self.root, task, synthetic=self.synthetic, allow_subset=self.allow_subset)


def data_source(env: dict | None = None, repo_dir=REPO_DATA, allow_subset: bool = False) -> DataSource:
    """Choose the ratings as docs/design.md (section 7) says: ``JIGSAWS_DIR`` when set; else real files in
    ``repo_dir``; else the synthetic sample in ``repo_dir``. All three tasks must be present.

    Raises
    ------
    ValueError
        JIGSAWS_DIR set but lacking a task's file, real files for only some tasks in ``repo_dir``,
        or no usable files at all.
    """
    env = os.environ if env is None else env
    repo_dir = Path(repo_dir)
    if env.get("JIGSAWS_DIR"):
        root = Path(env["JIGSAWS_DIR"]).expanduser()
        files = find_meta_files(root)
        missing = [t for t in TASKS if t not in files]
        if missing:
            raise ValueError(f"JIGSAWS_DIR={root} lacks meta_file_<Task>.txt for {missing} "
                             f"(layout <root>/<Task>/meta_file_<Task>.txt or flat)")
        return DataSource("JIGSAWS_DIR", root, files, allow_subset)
    for kind, synthetic in (("repository", False), ("synthetic", True)):
        files = find_meta_files(repo_dir, synthetic)
        if len(files) == len(TASKS):
            return DataSource(kind, repo_dir, files, allow_subset)
        if files and not synthetic:
            raise ValueError(f"{repo_dir} holds real meta files for {sorted(files)} only; add the "
                             f"others ({sorted(set(TASKS) - set(files))}) or remove them")
    raise ValueError(f"no JIGSAWS ratings: set JIGSAWS_DIR or put the release into {repo_dir} "
                     f"(the synthetic sample is made by {repo_dir / 'make_synthetic.py'})")
