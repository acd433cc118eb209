"""Throughput of `MirNavEnv` (our speed target: >= 10,000 env steps/s on one core).

One process, one env, one thread (PyBullet ``DIRECT`` runs in the calling thread): seeded uniform
random actions for ``steps`` steps, resetting whenever an episode terminates or is truncated. The
machine may be shared, so each repeat reports both wall-clock and process-CPU rates and the best
repeat is kept. Run with ``python -m peg_utils.experiments.mir.bench [--steps N] [--repeats K]``.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from .env import MirNavEnv


def measure(steps: int = 20_000, seed: int = 0) -> dict:
    """Run ``steps`` random-action steps; return steps, episodes, wall and CPU seconds and rates."""
    if int(steps) != steps or steps < 1:
        raise ValueError(f"steps must be an integer >= 1, got {steps}")
    actions = np.random.default_rng(seed).uniform(-1.0, 1.0, size=(int(steps), 2)).astype(np.float32)
    env = MirNavEnv()
    try:
        env.reset(seed=seed)
        episodes = 0
        wall, cpu = time.perf_counter(), time.process_time()
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
                episodes += 1
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    finally:
        env.close()
    return {"steps": int(steps), "episodes": episodes, "wall_s": wall, "cpu_s": cpu,
            "steps_per_s": steps / wall, "cpu_steps_per_s": steps / cpu}


def main(argv=None) -> float:
    """Print the env's steps/s (best wall-clock rate over the repeats) and return it."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="env steps per repeat (default 20000)")
    parser.add_argument("--repeats", type=int, default=3, help="repeats, the best is kept (default 3)")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats must be >= 1, got {args.repeats}")
    if args.steps < 1:
        parser.error(f"--steps must be >= 1, got {args.steps}")
    runs = []
    for k in range(args.repeats):
        run = measure(args.steps, seed=k)
        runs.append(run)
        print(f"  repeat {k + 1}: {run['steps']} steps, {run['episodes']} episodes, {run['wall_s']:.2f} s "
              f"wall -> {run['steps_per_s']:,.0f} steps/s ({run['cpu_steps_per_s']:,.0f} per CPU-second)",
              flush=True)
    best = max(run["steps_per_s"] for run in runs)
    load, cpus = os.getloadavg()[0], os.cpu_count()
    print(f"MirNavEnv: {best:,.0f} env steps/s on one core (target >= 10,000: "
          f"{'met' if best >= 10_000 else 'NOT met'}); 1-min load average {load:.1f} on {cpus} CPUs"
          + (" (busy machine: the per-CPU-second rate is the env's own speed)" if load > cpus - 1 else ""))
    return best


if __name__ == "__main__":
    main()
