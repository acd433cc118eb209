"""Driving demonstrations for notebook 04: 15 scripted drives on the highway, 3 batches of 5 (Sec. 4.3).

The paper recorded 15 teleoperated CARLA drives of about 30 s in 3 batches of 5 "with a common
behaviour within a batch, different across batches". We replace the human driver by a scripted
one whose style is fixed per batch (`BATCH_STYLES`) and jittered per demonstration (seeded):

- lateral: a deliberate sinusoidal weave about the target lane centre (amplitude ``drift_amp``),
  tracked with feed-forward + PD (natural frequency 2 rad/s, damping 0.8), plus an
  Ornstein-Uhlenbeck steering disturbance;
- longitudinal: cruise at ``v_des`` unless the lead vehicle is closer than the driver's preferred
  gap ``gap_des`` (constant-gap following), plus pedal noise.

Specs (App. "CARLA-AMT Survey") and their tanh scales are `SPECS` and `TANH_SCALES`.

Command line (refuses to overwrite existing files unless ``--force``)::

    python -m peg_utils.demos driving [--out data/demos/driving] [--seed 2022] [--force]
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from peg_utils import paper
from peg_utils.experiments.shared import record_files, verify_files
from peg_utils.io import ROOT, refuse_overwrite, staged_folder
from peg_utils.stl import Spec, normalize, score_matrix

from .env import (
    DT,
    LANE_TOLERANCE,
    MPH,
    SAFE_DISTANCE,
    SIGNALS,
    SPEED_LIMIT,
    VEHICLE_LENGTH,
    WHEELBASE,
    HighwayEnv,
    Vehicle,
    lane_centre,
)

DEFAULT_DIR = ROOT / "data" / "demos" / "driving"
REGENERATE = "python -m peg_utils.demos driving --force"
DEFAULT_SEED = 2022
N_PER_BATCH = 5
COLUMNS = ("t", "x", "y", *SIGNALS, "lead_gap", "steer", "accel")

SPECS = (
    Spec("phi1", f"always(d_lane <= {LANE_TOLERANCE})", ("d_lane",),
         f"keep within {LANE_TOLERANCE} m of the lane centre"),
    Spec("phi2", f"always(speed >= 0 and speed <= {SPEED_LIMIT:.4f})", ("speed",),
         f"keep the speed within [0, {paper.DRIVING_SPEED_LIMIT_MPH.value} mph]"),
    Spec("phi3", "always(safety_flag <= 0)", ("safety_flag",),
         f"never be closer than {SAFE_DISTANCE:g} m to a vehicle ahead in the lane"),
)
#: tanh scale per spec = one "unit of violation" in the spec's own units: the lane tolerance
#: (0.3 m), 5 mph (2.2352 m/s) of speed, one raised safety flag. A violation by one unit scores
#: tanh(-1) = -0.76 on every spec, which is what makes the normalised scores comparable.
TANH_SCALES = {"phi1": LANE_TOLERANCE, "phi2": 5 * MPH, "phi3": 1.0}

#: The paper's per-batch graphs (`peg_utils.paper`, App. "CARLA-AMT Survey").
PAPER_EDGES = paper.DRIVING_EDGES.value


@dataclass(frozen=True)
class DriverStyle:
    """A scripted driver and its scenario (units m, s, m/s, rad).

    ``lead`` is the lead vehicle in the ego's lane as (initial bumper gap, v0, amp, period).
    """

    name: str
    description: str
    v_des: float
    gap_des: float
    drift_amp: float
    drift_period: float
    steer_noise: float
    lead: tuple[float, float, float, float]


BATCH_STYLES = {
    1: DriverStyle("drifting", "weaves 0.55 m about the lane centre; keeps 25 m/s and a long gap",
                   v_des=25.0, gap_des=45.0, drift_amp=0.55, drift_period=7.0, steer_noise=0.0005,
                   lead=(60.0, 25.0, 1.0, 20.0)),
    2: DriverStyle("speeding", "cruises at ~30.3 m/s (68 mph) and, faster, weaves 0.7 m; lead far ahead",
                   v_des=30.3, gap_des=45.0, drift_amp=0.70, drift_period=7.0, steer_noise=0.0005,
                   lead=(90.0, 31.0, 0.5, 20.0)),
    3: DriverStyle("tailgating", "follows a fast lead ~9 m behind, exceeding the limit by 5-6 mph "
                   "and weaving ~0.6 m: every spec violated by about one tanh unit",
                   v_des=31.5, gap_des=9.0, drift_amp=0.60, drift_period=7.0, steer_noise=0.0005,
                   lead=(25.0, 29.2, 1.6, 18.0)),
}


def jitter(style: DriverStyle, rng: np.random.Generator) -> DriverStyle:
    """One demonstration's variation of a batch style (speed +-0.3 m/s, weave and gap +-10%)."""
    gap0, v0, amp, period = style.lead
    return replace(style, v_des=style.v_des + rng.uniform(-0.3, 0.3),
                   gap_des=style.gap_des * rng.uniform(0.9, 1.1),
                   drift_amp=style.drift_amp * rng.uniform(0.9, 1.1),
                   lead=(gap0, v0 + rng.uniform(-0.3, 0.3), amp, period * rng.uniform(0.9, 1.1)))


def drive(style: DriverStyle, seed: int, duration: float = 30.0) -> pd.DataFrame:
    """Roll out the scripted driver for ``duration`` s at 10 Hz; one row per step (see `COLUMNS`).

    Raises ValueError if the episode ends early (collision or leaving the road).
    """
    rng = np.random.default_rng(seed)
    steps = int(round(duration / DT))
    env = HighwayEnv(n_lanes=3, target_lane=1, max_steps=steps)
    gap0, v0, amp, period = style.lead
    traffic = [Vehicle(1, gap0 + VEHICLE_LENGTH, v0, amp, period, rng.uniform(0, 2 * np.pi)),
               Vehicle(0, rng.uniform(-30, 60), rng.uniform(23, 27)),
               Vehicle(2, rng.uniform(-30, 60), rng.uniform(27, 32))]
    obs, info = env.reset(seed=seed, options={"ego": (0.0, float(lane_centre(1)), 0.0, style.v_des),
                                              "traffic": traffic})
    phase = rng.uniform(0, 2 * np.pi)
    omega, zeta, k_v, k_gap, k_rel = 2.0, 0.8, 0.5, 0.3, 0.8
    steer_dist, pedal_dist = 0.0, 0.0
    rows = []
    for k in range(steps):
        offset, psi, v, _, gap, lead_v = (float(o) for o in obs)
        w = 2 * np.pi / style.drift_period
        e_ref, de_ref = (style.drift_amp * f(w * k * DT + phase) for f in (np.sin, np.cos))
        # feed-forward of the weave's lateral acceleration + PD on the tracking error
        a_lat = (-w ** 2 * e_ref - omega ** 2 * (offset - e_ref)
                 - 2 * zeta * omega * (v * np.sin(psi) - w * de_ref))
        steer_dist += -0.5 * steer_dist * DT + style.steer_noise * np.sqrt(DT) * rng.standard_normal()
        pedal_dist += -0.5 * pedal_dist * DT + 0.2 * np.sqrt(DT) * rng.standard_normal()
        steer = np.arctan(WHEELBASE * a_lat / max(v, 1.0) ** 2) + steer_dist
        follow = k_gap * (gap - style.gap_des) + k_rel * (lead_v - v)
        accel = min(k_v * (style.v_des - v), follow) + pedal_dist
        sig = info["signals"]
        rows.append((k * DT, env.state[0], env.state[1], *(sig[s] for s in SIGNALS), gap,
                     steer, accel))
        obs, _, terminated, _, info = env.step([steer, accel])
        if terminated:
            raise ValueError(f"style {style.name!r}, seed {seed}: episode ended at step {k + 1} "
                             f"(collision={info['collision']}, off_road={info['off_road']})")
    return pd.DataFrame(rows, columns=COLUMNS)


def generate(seed: int = DEFAULT_SEED) -> tuple[pd.DataFrame, list[pd.DataFrame]]:
    """All 15 demonstrations: (index with demo_id, batch, style, seed, duration_s; list of traces)."""
    rng = np.random.default_rng(seed)
    meta, demos = [], []
    for batch, style in BATCH_STYLES.items():
        for k in range(N_PER_BATCH):
            demo_seed = int(rng.integers(2 ** 31))
            duration = round(float(rng.uniform(27.0, 33.0)), 1)
            # the style's jitter and the drive's noise use independent streams of the demo's seed
            demos.append(drive(jitter(style, np.random.default_rng([demo_seed, 1])), demo_seed, duration))
            meta.append({"demo_id": f"b{batch}_d{k + 1}", "batch": batch, "style": style.name,
                         "seed": demo_seed, "duration_s": duration})
    return pd.DataFrame(meta), demos


def scores(demos, normalised: bool = True) -> pd.DataFrame:
    """Robustness of `SPECS` on each demo (dt = 0.1 s), tanh-normalised with `TANH_SCALES` by default."""
    Z = score_matrix(SPECS, list(demos), dt=DT)
    return normalize(Z, "tanh", TANH_SCALES) if normalised else Z


def save(meta: pd.DataFrame, demos, out: Path, force: bool = False) -> list[Path]:
    """Write ``<demo_id>.npz`` (one array per column, float64) and ``index.csv`` under ``out``.

    Raises FileExistsError naming the first existing file unless ``force``.
    """
    out = Path(out)
    paths = [out / f"{d}.npz" for d in meta["demo_id"]] + [out / "index.csv"]
    refuse_overwrite(paths, force, "pass --force to regenerate")
    with staged_folder(out, replaces="*.npz") as stage:  # the new set replaces the old one whole, or not at all
        for path, demo in zip(paths, demos):
            np.savez_compressed(stage / path.name, **{c: demo[c].to_numpy(dtype=float) for c in COLUMNS})
        meta.to_csv(stage / "index.csv", index=False)
        holds = {p.name: f"{len(d)} rows" for p, d in zip(paths, demos)}
        record_files(stage, {**holds, "index.csv": f"{len(meta)} rows"}, replace=True)
    return paths


def load(root: Path | str | None = None) -> tuple[pd.DataFrame, list[pd.DataFrame]]:
    """Read the demonstrations written by `save`: (index DataFrame, list of per-step DataFrames)."""
    root = Path(root) if root else DEFAULT_DIR
    index = root / "index.csv"
    if not index.exists():
        raise FileNotFoundError(f"{index} not found; run `python -m peg_utils.demos driving` to generate it")
    meta = pd.read_csv(index)
    if meta["demo_id"].duplicated().any():
        raise ValueError(f"{index}: demo_id {meta['demo_id'][meta['demo_id'].duplicated()].iloc[0]!r} is listed twice")
    verify_files(root, ["index.csv", *(f"{d}.npz" for d in meta["demo_id"])], REGENERATE)
    demos = []
    for demo_id in meta["demo_id"]:
        with np.load(root / f"{demo_id}.npz") as arrays:
            missing = set(COLUMNS) - set(arrays.files)
            if missing:
                raise ValueError(f"{root / demo_id}.npz lacks the arrays {sorted(missing)}")
            frame = pd.DataFrame({c: arrays[c] for c in COLUMNS})
        if not np.isfinite(frame.to_numpy()).all() or not (np.diff(frame["t"]) > 0).all():
            raise ValueError(f"{root / demo_id}.npz: values must be finite and t increasing (NaN or a duplicated row)")
        demos.append(frame)
    return meta, demos


def main(argv=None) -> None:
    """Command line: generate and save the 15 demonstrations."""
    parser = argparse.ArgumentParser(prog="python -m peg_utils.demos driving",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_DIR)
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED)
    parser.add_argument("--force", action="store_true", help="overwrite existing files")
    args = parser.parse_args(argv)
    meta, demos = generate(args.seed)
    try:
        paths = save(meta, demos, args.out, force=args.force)
    except FileExistsError as exc:
        raise SystemExit(f"error: {exc}") from None
    Z = scores(demos).set_axis(meta["demo_id"])
    print(f"wrote {len(paths)} files to {args.out}\n{Z.round(3).to_string()}")


if __name__ == "__main__":
    main(sys.argv[1:])
