"""Demonstrations of the 2-D car overtaking task: a scripted driver with human-like noise.

The paper used 8 demonstrations (6 good, 2 bad) recorded with a steering wheel and pedals; we do
not have them, so a scripted driver stands in. It follows a line around the parked car by pure
pursuit (lookahead ``lookahead``, the car's wheelbase is 1 since theta' = v tan(psi)) and holds a
cruise speed with a proportional pedal; on top of the steering and pedal commands it adds
Ornstein-Uhlenbeck jitter (a slowly wandering hand and foot, not white noise). Each demonstration
is a rollout of `Car2DEnv` (process noise included) and ends when the env terminates or truncates.

``python -m peg_utils.demos car2d [--force] [--out DIR]`` writes ``data/demos/car2d/``:
``demo_<k>.csv`` (one row per state), ``demos.json`` (the driver styles, seeds and outcomes) and
``scores.csv`` (raw and tanh-normalised robustness of the four specs of `car2d.experiment`).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from peg_utils.experiments.shared import record_files, verify_files
from peg_utils.io import ROOT, staged_folder

from . import env as car2d

DEMO_DIR = ROOT / "data" / "demos" / "car2d"
REGENERATE = "python -m peg_utils.demos car2d --force"
COLUMNS = (*car2d.STATE_NAMES, "psi", "a_pedal", "a_gear", "a_steer", "d_obs", "d_goal")


@dataclass(frozen=True)
class DriverStyle:
    """How one scripted demonstrator drives.

    name, label : identifier and "good" / "bad".
    pass_y : height of the overtaking line above the road (the parked car's top is at y = 8).
    cruise : target speed (units / s).
    target : where the driver heads after the overtake (the goal's centre for a good driver).
    lookahead : pure-pursuit lookahead distance.
    steer_jitter, pedal_jitter : std of the OU jitter added to the normalised steering / pedal.
    seed : seeds the env (start perturbation, process noise) and the jitter.
    """

    name: str
    label: str
    pass_y: float
    cruise: float
    target: tuple = car2d.GOAL_CENTER
    lookahead: float = 3.0
    steer_jitter: float = 0.15
    pedal_jitter: float = 0.15
    seed: int = 0

    def waypoints(self) -> np.ndarray:
        """The intended line: start, up to the overtaking line, along it past the car, to the target."""
        cx, h = car2d.OBSTACLE_CENTER[0], car2d.OBSTACLE_HALF
        return np.array([car2d.START[:2], (cx - h - 3.0, self.pass_y), (cx + h + 3.0, self.pass_y), self.target])


#: Six good drivers (different lines, speeds, steadiness) and two bad ones: one cuts back in too
#: early and hits the parked car, one overtakes wide and fast, misses the goal and runs off the road.
STYLES = (
    DriverStyle("good_1", "good", pass_y=12.0, cruise=3.0, seed=101),
    DriverStyle("good_2", "good", pass_y=13.0, cruise=3.4, seed=102, steer_jitter=0.1),
    DriverStyle("good_3", "good", pass_y=12.5, cruise=2.2, seed=103),
    DriverStyle("good_4", "good", pass_y=14.0, cruise=2.6, seed=104, pedal_jitter=0.25),
    DriverStyle("good_5", "good", pass_y=11.8, cruise=3.2, seed=105, steer_jitter=0.2),
    DriverStyle("good_6", "good", pass_y=13.5, cruise=1.9, seed=106, lookahead=3.5),
    DriverStyle("bad_clip", "bad", pass_y=8.8, cruise=2.8, seed=107, lookahead=2.5),
    DriverStyle("bad_offroad", "bad", pass_y=16.5, cruise=4.0, target=(31.0, 12.0), seed=108),
)


def _pursuit_point(path: np.ndarray, cum: np.ndarray, pos: np.ndarray, lookahead: float) -> np.ndarray:
    """Point ``lookahead`` further along the polyline than its closest point to ``pos``."""
    dense_s = np.linspace(0.0, cum[-1], 400)
    dense = np.column_stack([np.interp(dense_s, cum, path[:, 0]), np.interp(dense_s, cum, path[:, 1])])
    s = dense_s[np.argmin(np.hypot(*(dense - pos).T))] + lookahead
    if s <= cum[-1]:
        return np.array([np.interp(s, cum, path[:, 0]), np.interp(s, cum, path[:, 1])])
    direction = (path[-1] - path[-2]) / np.hypot(*(path[-1] - path[-2]))
    return path[-1] + (s - cum[-1]) * direction  # past the end: keep going straight


def drive(style: DriverStyle, env: car2d.Car2DEnv | None = None) -> pd.DataFrame:
    """Roll out one demonstration of ``style``; one row per state s_0..s_T (columns COLUMNS).

    The action columns of row t hold the action taken in state t (NaN in the final state).
    The frame's ``attrs`` carry the final ``event`` and the style's name and label.
    """
    env = env or car2d.Car2DEnv()
    env_seed, jitter_seed = np.random.SeedSequence(style.seed).generate_state(2)
    rng = np.random.default_rng(jitter_seed)
    path = style.waypoints()
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
    obs, info = env.reset(seed=int(env_seed))
    rows, jitter, done, event = [], np.zeros(2), False, None
    while not done:
        x, y, theta, v = obs[:4]
        pos = np.array([x, y])
        aim = _pursuit_point(path, cum, pos, style.lookahead) - pos
        alpha = np.angle(np.exp(1j * (np.arctan2(aim[1], aim[0]) - theta)))
        psi_star = np.arctan(2.0 * np.sin(alpha) / style.lookahead)
        v_star = min(style.cruise, 1.0 + 0.8 * info["d_goal"])
        jitter = 0.9 * jitter + np.sqrt(1 - 0.9 ** 2) * rng.normal(0.0, [style.pedal_jitter, style.steer_jitter])
        action = np.clip([1.5 * (v_star - v) / car2d.A_MAX + jitter[0], 1.0,
                          4.0 * (psi_star - info["psi"]) / car2d.STEER_RATE_MAX + jitter[1]], -1.0, 1.0)
        rows.append([*obs, info["psi"], *action, info["d_obs"], info["d_goal"]])
        obs, _, terminated, truncated, info = env.step(action)
        done, event = terminated or truncated, info["event"]
    rows.append([*obs, info["psi"], np.nan, np.nan, np.nan, info["d_obs"], info["d_goal"]])
    frame = pd.DataFrame(rows, columns=list(COLUMNS))
    frame.insert(0, "t", np.round(np.arange(len(frame)) * car2d.DT, 10))
    frame.attrs.update(event=event or "horizon", name=style.name, label=style.label)
    return frame


def generate(styles=STYLES) -> list[pd.DataFrame]:
    """All demonstrations, one DataFrame each (see `drive`)."""
    return [drive(style) for style in styles]


def save(demos: list[pd.DataFrame], out: Path, styles=STYLES, force: bool = False) -> list[Path]:
    """Write the demos, their metadata and their STL scores under ``out``; refuse to overwrite."""
    from .experiment import score_demos

    out = Path(out)
    names = [f"demo_{k}.csv" for k in range(len(demos))] + ["demos.json", "scores.csv"]
    with staged_folder(out, replaces="demo_*.csv", force=force) as stage:  # the old set stays whole on a failure
        for k, frame in enumerate(demos):
            frame.to_csv(stage / f"demo_{k}.csv", index=False, float_format="%.6g")
        meta = {"dt": car2d.DT, "styles": [asdict(s) for s in styles],
                "events": [d.attrs["event"] for d in demos], "lengths": [len(d) for d in demos]}
        (stage / "demos.json").write_text(json.dumps(meta, indent=1) + "\n")
        raw, normalised = score_demos(demos, names=[s.name for s in styles])
        table = raw.add_suffix("_raw").join(normalised.add_suffix("_tanh"))
        table.insert(0, "label", [s.label for s in styles])
        table.to_csv(stage / "scores.csv", index_label="demo", float_format="%.4f")
        holds = {f"demo_{k}.csv": f"{len(d)} rows" for k, d in enumerate(demos)}
        record_files(stage, {**holds, "demos.json": f"{len(demos)} demos", "scores.csv": f"{len(table)} rows"},
                     replace=True)
    return [out / name for name in names]


def load_demos(path: Path | str = DEMO_DIR) -> list[pd.DataFrame]:
    """Read the demonstrations written by `save` (attrs: name, label, event), in order."""
    path = Path(path)
    meta_file = path / "demos.json"
    if not meta_file.exists():
        raise FileNotFoundError(f"{meta_file} not found; run `python -m peg_utils.demos car2d` first")
    meta = json.loads(meta_file.read_text())
    verify_files(path, ["demos.json", *(f"demo_{k}.csv" for k in range(len(meta["events"])))], REGENERATE)
    demos = []
    for k, (style, event) in enumerate(zip(meta["styles"], meta["events"], strict=True)):
        frame = pd.read_csv(path / f"demo_{k}.csv")
        frame.attrs.update(event=event, name=style["name"], label=style["label"])
        demos.append(frame)
    return demos


def main(argv=None) -> int:
    """Command line: generate the 8 demonstrations and write them (``--force`` to overwrite)."""
    parser = argparse.ArgumentParser(prog="python -m peg_utils.demos car2d", description=__doc__.splitlines()[0])
    parser.add_argument("--force", action="store_true", help="overwrite existing demonstrations")
    parser.add_argument("--out", type=Path, default=DEMO_DIR, help=f"output folder (default {DEMO_DIR})")
    args = parser.parse_args(argv)
    try:
        paths = save(generate(), args.out, force=args.force)
    except FileExistsError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    for p in paths:
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
