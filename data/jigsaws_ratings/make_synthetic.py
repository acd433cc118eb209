"""Make the SYNTHETIC JIGSAWS-format rating sample (NOT real data): one file per task.

Generative model (documented in README.md; every number below is invented, none is fitted to the
real ratings; the criterion offsets only mimic the paper's published figure, Q highest and TM lowest):

- the release's design: surgeons B-I with levels B, G, H, I novice (N), C, F intermediate (I),
  D, E expert (E); trials 001-005 each, and each trial kept with probability 0.9;
- surgeon ability a_s ~ Normal(LEVEL_MEAN[level], 0.5^2);
- trial form f_t ~ Normal(0.1 * (trial_no - 1), 0.4^2) (a little practice effect), shared by
  the trial's six criteria;
- rating of criterion c = clip(round(a_s + f_t + OFFSET[c] + Normal(0, 0.6^2)), 1, 5);
- GRS total = sum of the six ratings (as in the release).

Usage: ``python data/jigsaws_ratings/make_synthetic.py [--out DIR] [--seed 2014] [--force]``.
Task k (0, 1, 2 in TASKS order) uses seed + k. Refuses to overwrite files unless --force.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from peg_utils.experiments.jigsaws.data import CRITERIA, SYNTHETIC_MARK, SYNTHETIC_PREFIX, TASKS, write_meta_file

SURGEON_LEVELS = {"B": "N", "C": "I", "D": "E", "E": "E", "F": "I", "G": "N", "H": "N", "I": "N"}
LEVEL_MEAN = {"N": 2.0, "I": 2.8, "E": 3.4}
OFFSET = {"TR": 0.0, "SNH": -0.2, "TM": -0.5, "FO": 0.3, "P": 0.0, "Q": 0.5}
TRIALS, KEEP = 5, 0.9
SD_SURGEON, SD_TRIAL, SD_CELL, PRACTICE = 0.5, 0.4, 0.6, 0.1
SEED = 2014


def synthetic_ratings(task: str, seed: int) -> pd.DataFrame:
    """One task's synthetic table (columns trial, skill, grs_total and the six criteria)."""
    rng = np.random.default_rng(seed)
    offset = np.array([OFFSET[c] for c in CRITERIA])
    rows = []
    for surgeon, level in SURGEON_LEVELS.items():
        ability = rng.normal(LEVEL_MEAN[level], SD_SURGEON)
        kept = rng.random(TRIALS) < KEEP
        for trial_no in np.flatnonzero(kept) + 1:
            form = rng.normal(PRACTICE * (trial_no - 1), SD_TRIAL)
            latent = ability + form + offset + rng.normal(0.0, SD_CELL, len(CRITERIA))
            scores = np.clip(np.rint(latent), 1, 5).astype(int)
            rows.append({"trial": f"{task}_{surgeon}{trial_no:03d}", "skill": level,
                         "grs_total": int(scores.sum()), **dict(zip(CRITERIA, scores.tolist()))})
    return pd.DataFrame(rows)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--force", action="store_true", help="overwrite existing files")
    args = parser.parse_args(argv)
    for k, task in enumerate(TASKS):
        header = (f"{SYNTHETIC_MARK} sample in the JIGSAWS meta_file format - NOT real JIGSAWS ratings; "
                  f"made by data/jigsaws_ratings/make_synthetic.py --seed {args.seed} (task seed "
                  f"{args.seed + k}); see README.md")
        path = args.out / f"{SYNTHETIC_PREFIX}meta_file_{task}.txt"
        try:
            write_meta_file(synthetic_ratings(task, args.seed + k), path, header, overwrite=args.force)
        except FileExistsError as exc:
            raise SystemExit(f"make_synthetic: {exc}") from None
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
