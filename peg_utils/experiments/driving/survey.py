"""The driving user study (Sec. 4.3, App. "CARLA-AMT Survey"): answer schema, loader, simulated study.

The paper's 146 Mechanical Turk answers are not public. This module defines the CSV a real study
would export (one row per participant, `COLUMNS`), validates and loads it (dropping failed attention
checks as the paper did: 150 recruited -> 146 kept), and simulates a study in the same schema
(`simulate_study`, generative model in `StudyModel`). The analysis is in `driving.analysis`.

Schema (one row per participant; "row N" in error messages counts data rows from 1, header excluded):

- ``participant_id``: non-empty, unique; ``batch``: 1..3 (which 5 videos the participant saw);
- demographics: ``age`` 18..100, ``gender`` in `GENDERS`, ``years_driving`` 0..age,
  ``games`` (experience with video games) in `GAMES`;
- ``likert_v{1..5}_{phi1,phi2,phi3}``: Likert 1 (worst) .. 5 (best) per video and spec;
- ``overall_{spec}``: the overall behaviour over the batch's 5 videos w.r.t. each spec, 1..3;
- ``priority_{spec}``: how the participant would prioritise each spec, 1 (lowest) .. 3 (highest);
- ``attention_answer``: the answer to the control question (colour of the car, the same in all
  videos); a row passes when it equals the correct answer, ignoring case and surrounding spaces.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from peg_utils.io import atomic_write, refuse_overwrite
from peg_utils.peglearn import rank_levels

SPECS = ("phi1", "phi2", "phi3")
SPEC_QUESTIONS = {"phi1": "the driver stays close to the lane centre",
                  "phi2": "the driver respects the speed limit of the highway",
                  "phi3": "the driver keeps a safe distance to the lead vehicle(s)"}
BATCHES = (1, 2, 3)
N_VIDEOS = 5
GENDERS = ("male", "female", "other", "no answer")
GAMES = ("never", "rarely", "sometimes", "often")
ATTENTION_QUESTION = "What was the colour of the car you followed in the videos?"
ATTENTION_ANSWER = "blue"
WRONG_ANSWERS = ("red", "white", "black", "green")

LIKERT_COLUMNS = tuple(f"likert_v{v}_{s}" for v in range(1, N_VIDEOS + 1) for s in SPECS)
OVERALL_COLUMNS = tuple(f"overall_{s}" for s in SPECS)
PRIORITY_COLUMNS = tuple(f"priority_{s}" for s in SPECS)
COLUMNS = ("participant_id", "batch", "age", "gender", "years_driving", "games",
           *LIKERT_COLUMNS, *OVERALL_COLUMNS, *PRIORITY_COLUMNS, "attention_answer")
INTEGER_RANGES = {"batch": (1, 3), "age": (18, 100), "years_driving": (0, 100),
                  **{c: (1, 5) for c in LIKERT_COLUMNS}, **{c: (1, 3) for c in OVERALL_COLUMNS},
                  **{c: (1, 3) for c in PRIORITY_COLUMNS}}
CATEGORIES = {"gender": GENDERS, "games": GAMES}
MAX_LISTED_ERRORS = 20


def _row_label(df: pd.DataFrame, i: int) -> str:
    pid = df["participant_id"].iloc[i] if "participant_id" in df else None
    return f"row {i + 1}" + ("" if pd.isna(pid) or str(pid).strip() == "" else f" ({str(pid).strip()})")


def validate_survey(df: pd.DataFrame) -> pd.DataFrame:
    """Check every field of every row against the schema and return a typed copy.

    Integers become int64, categories lower-case, ids and answers stripped strings. Columns not
    in the schema are kept unchanged.

    Raises
    ------
    ValueError
        Listing each problem as ``row N (participant): column = value: what is wrong`` (up to 20),
        or naming the missing columns.
    """
    if not isinstance(df, pd.DataFrame):
        raise ValueError(f"survey must be a DataFrame, got {type(df).__name__}")
    missing = [c for c in COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"survey lacks the columns {missing}")
    if df.empty:
        raise ValueError("survey has no rows")
    out = df.copy()
    errors: list[str] = []

    def bad(mask, col, problem):
        for i in np.flatnonzero(np.asarray(mask)):
            value = df[col].iloc[i]
            value = value.item() if isinstance(value, np.generic) else value
            errors.append(f"{_row_label(df, i)}: {col} = {value!r}: {problem}")

    for col in ("participant_id", "attention_answer"):
        text = df[col].astype("string").str.strip()
        bad((text.isna() | (text == "")).fillna(True), col, "missing")
        out[col] = text.astype(object)
    ids = out["participant_id"]
    bad(ids.notna() & ids.duplicated(keep=False), "participant_id", "duplicated")
    for col, (lo, hi) in INTEGER_RANGES.items():
        values = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
        bad(np.isnan(values), col, "missing or not a number")
        finite = ~np.isnan(values)
        whole = finite & (values == np.round(values))
        bad(finite & ~whole, col, "not an integer")
        bad(whole & ((values < lo) | (values > hi)), col, f"outside {lo}..{hi}")
        out[col] = np.where(finite, values, 0).astype(np.int64)
    for col, allowed in CATEGORIES.items():
        text = df[col].astype("string").str.strip().str.lower()
        bad(~text.isin(allowed).fillna(False), col, f"not one of {allowed}")
        out[col] = text.astype(object)
    if not errors:
        bad(out["years_driving"] > out["age"], "years_driving", "exceeds the participant's age")
    if errors:
        more = f"\n... and {len(errors) - MAX_LISTED_ERRORS} more" if len(errors) > MAX_LISTED_ERRORS else ""
        listed = "\n".join(errors[:MAX_LISTED_ERRORS])
        raise ValueError(f"survey has {len(errors)} invalid fields:\n{listed}{more}")
    return out


def attention_passed(df: pd.DataFrame, correct_answer: str = ATTENTION_ANSWER) -> pd.Series:
    """Boolean Series: the control question was answered correctly (case and spaces ignored)."""
    return df["attention_answer"].astype("string").str.strip().str.lower() == correct_answer.strip().lower()


def load_survey(source, correct_answer: str = ATTENTION_ANSWER, drop_failed: bool = True) -> pd.DataFrame:
    """Read a survey (CSV path or DataFrame), validate it and drop failed attention checks.

    Returns the typed rows that passed (all rows if ``drop_failed=False``), with
    ``attrs["n_recruited"]`` and ``attrs["n_failed_attention"]``.

    Raises
    ------
    ValueError
        Invalid fields (see `validate_survey`), or no participant passed the attention check;
        FileNotFoundError if the path does not exist.
    """
    raw = source if isinstance(source, pd.DataFrame) else pd.read_csv(Path(source), dtype=str,
                                                                      keep_default_na=False, na_values=[""])
    survey = validate_survey(raw)
    passed = attention_passed(survey, correct_answer).to_numpy()
    if drop_failed and not passed.any():
        answers = sorted(set(survey["attention_answer"].astype(str)))[:3]
        raise ValueError(f"every one of the {len(survey)} participants failed the attention check (expected "
                         f"{correct_answer!r}, got e.g. {answers}); pass the correct answer as correct_answer")
    kept = survey[passed].reset_index(drop=True) if drop_failed else survey
    kept.attrs = {"n_recruited": len(survey), "n_failed_attention": int((~passed).sum())}
    return kept


def save_survey(df: pd.DataFrame, path, overwrite: bool = False) -> Path:
    """Validate and write a survey as CSV in `COLUMNS` order, atomically (a failed write leaves the old
    file whole); refuses to overwrite unless asked."""
    path = Path(path)
    refuse_overwrite([path], overwrite, "pass overwrite=True to replace it")
    text = validate_survey(df)[list(COLUMNS)].to_csv(index=False)
    return atomic_write(path, text.encode())


#: Seed of the committed simulated study (data/survey/simulated_study.csv): the paper's survey date,
#: fixed before simulating.
STUDY_SEED = 20220110
#: Where the simulated priorities come from (see `StudyModel.priorities`).
PRIORITY_MODELS = ("perceived", "inverse", "random")


@dataclass(frozen=True)
class StudyModel:
    """Generative model of the simulated study; parameters fixed a priori (not fitted to the paper).

    Participant i of batch b watches videos v = 1..5 whose true performance on spec s is the
    tanh-normalised STL score z[b][v, s] in (-1, 1), and perceives it as
    ``p[i, v, s] = z[b][v, s] + bias[i, s] + noise[i, v, s]`` with ``bias ~ N(0, bias_sd^2)`` (a
    personal, persistent reading of each spec) and ``noise ~ N(0, noise_sd^2)`` (per item).

    - Likert item: ``clip(round(3 + 2 p), 1, 5)`` (so z = -1, 0, 1 map to 1, 3, 5);
    - overall rating of spec s: ``clip(round(2 + mean_v p[i, v, s]), 1, 3)``;
    - priorities: spec s gets level ``3 - #{t : L_t - L_s >= tie_margin}`` where L is the
      participant's mean Likert per spec, i.e. the better a spec was perceived to be performed,
      the higher its priority, and specs within ``tie_margin`` Likert points share a level (the
      eq. 2 weights of Alg. 1 applied to L with eps = tie_margin); with probability
      ``p_random_priority`` the participant instead answers uniformly among the 27 assignments;
    - ``priorities`` chooses where the stated priorities come from: ``"perceived"`` (the rule
      above, the main model), ``"inverse"`` (they depend on the videos, but the *worse* a spec
      was perceived to be performed, the higher its priority: "fix the weakest first", the
      opposite of PeGLearn's ordering) or ``"random"`` (the null model: uniform over the 27
      assignments, independent of the videos);
    - attention: ``n_attention_fail`` participants, drawn uniformly, give a wrong colour;
    - demographics: age ~ N(age_mean, age_sd) rounded and clipped to ``age_range``; years of
      driving = age minus a licence age uniform in ``licence_age``; gender with ``p_gender``;
      video-game experience uniform over `GAMES`.

    The defaults make participants' priorities moderately consistent with the videos: one Likert
    point is 0.5 in z units, so the personal bias (SD 0.35, 0.7 Likert points) is comparable to
    the differences between specs within a batch.
    """

    n_per_batch: int = 50
    n_attention_fail: int = 4
    bias_sd: float = 0.35
    noise_sd: float = 0.3
    tie_margin: float = 0.5
    p_random_priority: float = 0.2
    priorities: str = "perceived"
    age_mean: float = 41.0
    age_sd: float = 12.0
    age_range: tuple[int, int] = (22, 79)
    licence_age: tuple[int, int] = (16, 21)
    p_gender: tuple[float, float, float, float] = (0.5, 0.49, 0.01, 0.0)

    def __post_init__(self):
        if self.n_per_batch < 1 or not 0 <= self.n_attention_fail <= self.n_per_batch * len(BATCHES):
            raise ValueError(f"need n_per_batch >= 1 and 0 <= n_attention_fail <= all participants: {self}")
        if min(self.bias_sd, self.noise_sd, self.tie_margin) < 0 or not 0 <= self.p_random_priority <= 1:
            raise ValueError(f"SDs and tie_margin must be >= 0 and p_random_priority in [0, 1]: {self}")
        if self.priorities not in PRIORITY_MODELS:
            raise ValueError(f"priorities must be one of {PRIORITY_MODELS}, got {self.priorities!r}")
        if len(self.p_gender) != len(GENDERS) or not np.isclose(sum(self.p_gender), 1):
            raise ValueError(f"p_gender needs {len(GENDERS)} probabilities summing to 1, got {self.p_gender}")

    def to_dict(self) -> dict:
        """The parameters as a plain dict (for the notebook's table)."""
        return asdict(self)


def simulate_study(video_scores: Mapping[int, np.ndarray], model: StudyModel | None = None,
                   seed: int = 0) -> pd.DataFrame:
    """Simulate the survey answers of ``3 * model.n_per_batch`` participants (see `StudyModel`).

    Parameters
    ----------
    video_scores : mapping batch -> array (5, 3)
        The tanh-normalised scores of each batch's videos on phi1..phi3 (columns in `SPECS` order).
    model : StudyModel, optional
    seed : int

    Returns
    -------
    DataFrame in the schema of `COLUMNS`, every participant including failed attention checks.
    """
    model = model or StudyModel()
    if set(video_scores) != set(BATCHES):
        raise ValueError(f"video_scores needs the batches {BATCHES}, got {sorted(video_scores)}")
    shapes = {b: np.shape(video_scores[b]) for b in BATCHES}
    if any(shape != (N_VIDEOS, len(SPECS)) for shape in shapes.values()):
        raise ValueError(f"each batch needs scores of shape ({N_VIDEOS}, {len(SPECS)}), got {shapes}")
    Z = np.stack([np.asarray(video_scores[b], dtype=float) for b in BATCHES])
    if not np.isfinite(Z).all():
        raise ValueError("video_scores contain NaN or inf")
    rng = np.random.default_rng(seed)
    n = model.n_per_batch * len(BATCHES)
    batch = np.repeat(BATCHES, model.n_per_batch)
    bias = rng.normal(0.0, model.bias_sd, (n, 1, len(SPECS)))
    perceived = Z[batch - 1] + bias + rng.normal(0.0, model.noise_sd, (n, N_VIDEOS, len(SPECS)))
    likert = np.clip(np.rint(3 + 2 * perceived), 1, 5).astype(int)
    overall = np.clip(np.rint(2 + perceived.mean(axis=1)), 1, 3).astype(int)
    sign = -1.0 if model.priorities == "inverse" else 1.0
    priority = rank_levels(sign * likert.mean(axis=1), model.tie_margin)
    careless = rng.random(n) < (1.0 if model.priorities == "random" else model.p_random_priority)
    priority[careless] = rng.integers(1, 4, (int(careless.sum()), len(SPECS)))
    answer = np.full(n, ATTENTION_ANSWER, dtype=object)
    failed = rng.choice(n, model.n_attention_fail, replace=False)
    answer[failed] = rng.choice(WRONG_ANSWERS, failed.size)
    age = np.clip(np.rint(rng.normal(model.age_mean, model.age_sd, n)), *model.age_range).astype(int)
    licence = rng.integers(model.licence_age[0], model.licence_age[1] + 1, n)
    frame = {"participant_id": [f"P{k + 1:03d}" for k in range(n)], "batch": batch, "age": age,
             "gender": rng.choice(GENDERS, n, p=model.p_gender),
             "years_driving": np.maximum(age - licence, 0),
             "games": rng.choice(GAMES, n)}
    frame.update(zip(LIKERT_COLUMNS, likert.reshape(n, -1).T))
    frame.update(zip(OVERALL_COLUMNS, overall.T))
    frame.update(zip(PRIORITY_COLUMNS, priority.T))
    frame["attention_answer"] = answer
    return pd.DataFrame(frame, columns=list(COLUMNS))


def demographics(df: pd.DataFrame) -> dict:
    """The paper's demographic summary: n, gender counts, age range and mean, mean years of driving."""
    return {"n": len(df), **{f"n_{g}": int((df["gender"] == g).sum()) for g in GENDERS},
            "age_min": int(df["age"].min()), "age_max": int(df["age"].max()),
            "age_mean": float(df["age"].mean()), "years_driving_mean": float(df["years_driving"].mean())}
