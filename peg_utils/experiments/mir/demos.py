"""MiR100 navigation demonstrations: rollouts of PPO checkpoints trained on the expert reward (Sec. 4.2).

The paper "obtained 30 demonstrations, of which 15 were incomplete (i.e., collided with obstacle or
failed to reach the goal in time) by training an RL agent on an expert reward function and recording
trajectories at different training intervals". We do the same with `MirNavEnv`:

1. Train PPO (stable-baselines3 defaults, ``seed``, 4 envs, one torch thread) on the env's own
   (expert) reward for ``total_steps`` steps, saving ``n_checkpoints`` evenly spaced checkpoints
   into a temporary folder (or ``--checkpoints DIR``; never committed).
2. Round-robin over the checkpoints: in round j, checkpoint i rolls out one episode of its stochastic
   policy on the layout of seed ``ROLLOUT_SEED + j * n_checkpoints + i`` (torch seeded with the same
   number). A success is kept while fewer than 15 successes are kept, a failure (collision or
   timeout) while fewer than 15 failures are kept; everything else is discarded. Rounds go on until
   both halves are full (an error after ``max_rounds``). The selection is by outcome only, so the
   demonstrations' 50% success rate is by construction, as in the paper.

``python -m peg_utils.demos mir [--force]`` writes ``data/demos/mir/``: ``demo_<k>.npz`` (k = 0..29,
successes first) and ``demos.json`` (index, budget, outcomes) and a README (schema).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from peg_utils.experiments.shared import record_files, verify_files
from peg_utils.io import ROOT, refuse_overwrite, staged_folder

from .env import DT, MirNavEnv

DEMO_DIR = ROOT / "data" / "demos" / "mir"
REGENERATE = "python -m peg_utils.demos mir --force"
TRAIN_SEED, ROLLOUT_SEED = 0, 10_000
TOTAL_STEPS, N_CHECKPOINTS, N_ENVS = 900_000, 10, 4
N_PER_KIND = 15
STATE_NAMES = ("p", "theta", "v", "w", *(f"lidar_{i}" for i in range(1, 17)))


def train_checkpoints(folder: Path, total_steps: int = TOTAL_STEPS, n_checkpoints: int = N_CHECKPOINTS,
                      seed: int = TRAIN_SEED, progress: bool = True) -> list[tuple[int, Path]]:
    """Train PPO (sb3 defaults) on the expert reward; return [(env steps, checkpoint path), ...]."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CheckpointCallback
    from stable_baselines3.common.env_util import make_vec_env

    from peg_utils.rl.sb3 import TqdmCallback, silent_logger, torch_threads

    if total_steps < n_checkpoints * N_ENVS or n_checkpoints < 1:
        raise ValueError(f"need n_checkpoints >= 1 and total_steps >= {N_ENVS} per checkpoint, "
                         f"got {total_steps} and {n_checkpoints}")
    folder = Path(folder)
    every = total_steps // n_checkpoints // N_ENVS  # CheckpointCallback counts vec-env steps
    callbacks = [CheckpointCallback(every, str(folder), name_prefix="ppo_expert")]
    if progress:
        callbacks.append(TqdmCallback(total_steps, "PPO on the expert reward"))
    with torch_threads(1):
        model = PPO("MlpPolicy", make_vec_env(MirNavEnv, n_envs=N_ENVS, seed=seed), seed=seed,
                    device="cpu", verbose=0)
        model.set_logger(silent_logger())
        model.learn(total_steps, callback=callbacks)
    found = sorted(folder.glob("ppo_expert_*_steps.zip"), key=lambda p: int(p.stem.split("_")[-2]))
    return [(int(p.stem.split("_")[-2]), p) for p in found]


def rollout(model, env: MirNavEnv, seed: int) -> dict:
    """One episode of the model's stochastic policy on the layout of ``seed`` (torch seeded too)."""
    import torch

    torch.manual_seed(seed)
    obs, info = env.reset(seed=seed)
    states, actions, poses = [obs], [], [(info["x"], info["y"], info["yaw"])]
    start = poses[0]
    done = False
    while not done:
        action = model.predict(obs, deterministic=False)[0]
        obs, _, terminated, truncated, info = env.step(action)
        states.append(obs)
        actions.append(np.clip(action, -1.0, 1.0))
        poses.append((info["x"], info["y"], info["yaw"]))
        done = terminated or truncated
    return {"states": np.asarray(states, dtype=np.float32), "actions": np.asarray(actions, dtype=np.float32),
            "pose": np.asarray(poses, dtype=np.float32), "start_pose": np.asarray(start),
            "goal": info["goal"], "obstacles": info["obstacles"], "outcome": info["final_status"],
            "seed": int(seed)}


def select_demos(checkpoints: list[tuple[int, Path]], n_per_kind: int = N_PER_KIND, max_rounds: int = 60,
                 rollout_seed: int = ROLLOUT_SEED) -> tuple[list[dict], int]:
    """Round-robin rollouts until ``n_per_kind`` successes and failures (module doc, step 2).

    Returns the demos (successes first, each in the order found) and the number of episodes rolled out.
    """
    from stable_baselines3 import PPO

    from peg_utils.rl.sb3 import torch_threads

    models = [(steps, PPO.load(path, device="cpu")) for steps, path in checkpoints]
    env = MirNavEnv()
    good, bad, episodes = [], [], 0
    try:
        with torch_threads(1):
            for j in range(max_rounds):
                for i, (steps, model) in enumerate(models):
                    demo = rollout(model, env, rollout_seed + j * len(models) + i)
                    demo["checkpoint_steps"] = steps
                    episodes += 1
                    kept = good if demo["outcome"] == "success" else bad
                    if len(kept) < n_per_kind:
                        kept.append(demo)
                if len(good) == len(bad) == n_per_kind:
                    return good + bad, episodes
    finally:
        env.close()
    raise RuntimeError(f"after {episodes} rollouts only {len(good)} successes and {len(bad)} failures "
                       f"(need {n_per_kind} each); train longer")


def save(demos: list[dict], out: Path, meta: dict, force: bool = False) -> list[Path]:
    """Write ``demo_<k>.npz`` and ``demos.json`` under ``out``; refuse to overwrite without ``force``."""
    out = Path(out)
    paths, index = [], []
    with staged_folder(out, replaces="demo_*.npz", force=force) as stage:  # the old set stays whole on a failure
        for k, d in enumerate(demos):
            paths.append(out / f"demo_{k:02d}.npz")
            np.savez_compressed(stage / paths[-1].name, states=d["states"], actions=d["actions"], pose=d["pose"],
                                time=np.round(np.arange(len(d["states"])) * DT, 10).astype(np.float32),
                                start_pose=d["start_pose"], goal=d["goal"], obstacles=d["obstacles"],
                                outcome=np.array(d["outcome"]), seed=d["seed"],
                                checkpoint_steps=d["checkpoint_steps"])
            index.append({"file": paths[-1].name, "outcome": d["outcome"], "length": len(d["states"]),
                          "seed": d["seed"], "checkpoint_steps": d["checkpoint_steps"]})
        paths.append(out / "demos.json")
        (stage / "demos.json").write_text(json.dumps({**meta, "dt": DT, "state_names": list(STATE_NAMES),
                                                      "demos": index}, indent=1) + "\n")
        record_files(stage, {**{e["file"]: f"{e['length']} states" for e in index},
                             "demos.json": f"{len(index)} demos"}, replace=True)
    return paths


def load_demos(path: Path | str = DEMO_DIR) -> list[dict]:
    """Read the demonstrations written by `save`: a list of dicts of arrays (keys as in the README)."""
    path = Path(path)
    meta_file = path / "demos.json"
    if not meta_file.exists():
        raise FileNotFoundError(f"{meta_file} not found; run `python -m peg_utils.demos mir` first")
    meta = json.loads(meta_file.read_text())
    verify_files(path, ["demos.json", *(e["file"] for e in meta["demos"])], REGENERATE)
    demos = []
    for entry in meta["demos"]:
        with np.load(path / entry["file"]) as f:
            demo = {key: f[key] for key in f.files}
        demo["outcome"] = str(demo["outcome"])
        if demo["states"].ndim != 2 or demo["states"].shape[1] != len(STATE_NAMES):
            raise ValueError(f"{entry['file']}: states must be (L, {len(STATE_NAMES)}), "
                             f"got {demo['states'].shape}")
        if not np.isfinite(demo["states"]).all() or not (np.diff(demo["time"]) > 0).all():
            raise ValueError(f"{entry['file']}: states must be finite and the time steps increasing "
                             "(NaN or a duplicated row)")
        if len(demo["actions"]) != len(demo["states"]) - 1:
            raise ValueError(f"{entry['file']}: need one action per transition, got {len(demo['actions'])} "
                             f"actions for {len(demo['states'])} states")
        demos.append(demo)
    return demos


def main(argv=None) -> int:
    """Command line: train, select and write the 30 demonstrations (``--force`` to overwrite)."""
    parser = argparse.ArgumentParser(prog="python -m peg_utils.demos mir",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--force", action="store_true", help="overwrite existing demonstrations")
    parser.add_argument("--out", type=Path, default=DEMO_DIR, help=f"output folder (default {DEMO_DIR})")
    parser.add_argument("--steps", type=int, default=TOTAL_STEPS, help=f"PPO steps (default {TOTAL_STEPS})")
    parser.add_argument("--checkpoints", type=Path, default=None,
                        help="keep the checkpoints in this folder (default: a temporary folder, deleted)")
    args = parser.parse_args(argv)
    try:  # checked before the long training, again by `save`
        refuse_overwrite(sorted(Path(args.out).glob("demo_*.npz")), args.force)
    except FileExistsError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="mir_ppo_") as tmp:
        folder = args.checkpoints or Path(tmp)
        checkpoints = train_checkpoints(folder, args.steps)
        train_s = time.perf_counter() - start
        demos, episodes = select_demos(checkpoints)
    meta = {"train": {"algo": "PPO", "hyperparameters": "stable-baselines3 defaults", "n_envs": N_ENVS,
                      "seed": TRAIN_SEED, "total_steps": args.steps, "train_s": round(train_s, 1),
                      "checkpoint_steps": [s for s, _ in checkpoints]},
            "selection": {"rollout_seed": ROLLOUT_SEED, "episodes_rolled_out": episodes,
                          "policy": "stochastic", "per_kind": N_PER_KIND},
            "runtime_s": round(time.perf_counter() - start, 1)}
    for p in save(demos, args.out, meta, force=args.force):
        print(f"wrote {p}")
    print(f"PPO {args.steps} steps in {train_s:.0f} s; {episodes} rollouts; total {meta['runtime_s']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
