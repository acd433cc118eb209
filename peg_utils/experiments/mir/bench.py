"""Throughput of `MirNavEnv` (our speed target: >= 10,000 env steps/s on one core), and of training on it.

One process, one env, one thread (PyBullet ``DIRECT`` runs in the calling thread): seeded uniform
random actions for ``steps`` steps, resetting whenever an episode terminates or is truncated. The
machine may be shared, so each repeat reports both wall-clock and process-CPU rates and the best
repeat is kept. Run with ``python -m peg_utils.experiments.mir.bench [--steps N] [--repeats K]``.

`training_speed` trains notebook 03's PPO and TD3 (the full budget's settings, expert reward, one torch
thread) in two processes at once, so both cores are busy as in a real run, and splits each run's time
into collecting rollouts (the env's steps, at the env's own measured speed, and the rest: policy
forward passes and buffers) and updating the networks (our targets: >= 4,000 env steps/s per PPO job
and >= 1,000 per TD3 job).

`td3_update_cost` times TD3's gradient steps alone for a few batch sizes and network widths (two
processes at once), and `td3_ceiling` turns one into the most env steps/s TD3 can train at when it makes
one gradient step per ``budgets.TD3_ENVS`` transitions and nothing else took time. Run
``python -m peg_utils.experiments.mir.bench --td3-updates``.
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


def cores_busy_elsewhere(seconds: float = 1.0) -> float:
    """How many cores other processes kept busy over ``seconds`` while this one slept (psutil's system-wide
    CPU utilisation, in cores): about 0 on an idle machine, about 2 beside two training runs. A timing said to
    run "with nothing else running" records it, so that the claim is measured, not typed."""
    import psutil

    return round(psutil.cpu_percent(interval=seconds) / 100 * psutil.cpu_count(), 2)


def measure_best(steps: int = 20_000, repeats: int = 3) -> dict:
    """`measure` ``repeats`` times (seeds 0, 1, ...) and keep the fastest repeat, as `timeit` advises: on a
    shared machine a slower repeat also timed its neighbours. Every repeat's own result is under
    ``"repeats"``, and the cores other processes kept busy just before (`cores_busy_elsewhere`) under
    ``"cores_busy_elsewhere"``."""
    if int(repeats) != repeats or repeats < 1:
        raise ValueError(f"repeats must be an integer >= 1, got {repeats}")
    busy = cores_busy_elsewhere()
    runs = [measure(steps, seed=k) for k in range(int(repeats))]
    best = max(runs, key=lambda run: run["steps_per_s"])
    return {**best, "repeats": runs, "cores_busy_elsewhere": busy}


#: Per-job training speed targets (env steps/s, both cores busy).
TRAINING_TARGETS = {"PPO": 4_000, "TD3": 1_000}


def _train_timed(job: tuple[str, int]) -> dict:
    """Train ``algo`` for ``steps`` env steps on the expert reward; wall time split into collecting
    rollouts and updating (sb3 calls the rollout hooks around every collection)."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    from . import budgets
    from . import experiment as me

    algo, steps = job
    torch.set_num_threads(1)

    class Timer(BaseCallback):
        def __init__(self):
            super().__init__()
            self.collect = 0.0
            self.mark = None

        def _on_rollout_start(self):
            self.mark = time.perf_counter()

        def _on_rollout_end(self):
            self.collect += time.perf_counter() - self.mark

        def _on_step(self):
            return True

    cfg, timer = budgets.config("full"), Timer()
    start = time.perf_counter()
    me.train_agent(algo, None, None, steps, seed=0, progress=False, callback=timer, gamma=cfg.gamma,
                   n_envs=cfg.ppo_envs if algo == "PPO" else cfg.td3_envs, td3=cfg.td3, ppo=cfg.ppo)
    wall = time.perf_counter() - start
    return {"algo": algo, "steps": steps, "wall_s": wall, "collect_s": timer.collect,
            "steps_per_s": steps / wall}


def training_speed(ppo_steps: int = 60_000, td3_steps: int = 10_000, env_steps_per_s: float | None = None,
                   side_by_side: bool = True) -> list:
    """`_train_timed` for PPO and TD3 side by side (two processes; ``side_by_side=False``: one after the other
    in this one, for a smoke test); each with its share of time in the env (at ``env_steps_per_s``, measured
    alone if not given), the rest of collection, and updates."""
    from joblib import Parallel, delayed

    env_rate = env_steps_per_s or measure(10_000)["steps_per_s"]
    jobs = (("PPO", ppo_steps), ("TD3", td3_steps))
    rows = Parallel(n_jobs=2 if side_by_side else 1)(map(delayed(_train_timed), jobs))  # 1: in this process
    for row in rows:
        env = min(row["steps"] / env_rate, row["collect_s"])
        row.update(env_share=env / row["wall_s"], policy_share=(row["collect_s"] - env) / row["wall_s"],
                   update_share=1 - row["collect_s"] / row["wall_s"], target=TRAINING_TARGETS[row["algo"]],
                   env_ratio=row["steps_per_s"] / env_rate, side_by_side=side_by_side)
    return rows


def training_text(rows: list) -> str:
    """One line per algorithm: speed against its target and where the time goes."""
    return "\n".join(
        f"{r['algo']} training: {r['steps_per_s']:,.0f} env steps/s per job "
        f"{'with both cores busy' if r['side_by_side'] else 'alone'}, "
        f"{r['env_ratio']:.2f} of the env's own speed (target >= {r['target']:,}: "
        f"{'met' if r['steps_per_s'] >= r['target'] else 'NOT met'}); time in env steps {r['env_share']:.0%}, "
        f"policy forward passes and buffers {r['policy_share']:.0%}, network updates {r['update_share']:.0%}"
        for r in rows)


def _update_ms(job: tuple[int, int, int], fill_steps: int = 1_000) -> dict:
    """Mean milliseconds per TD3 gradient step at batch ``job[0]`` and width ``job[1]`` (two hidden layers),
    over ``job[2]`` steps, after ``fill_steps`` env steps filled the replay buffer (the full budget's other
    settings)."""
    import torch

    from . import budgets
    from . import experiment as me

    batch, width, updates = job
    torch.set_num_threads(1)
    cfg = budgets.config("full")
    td3 = dict(cfg.td3, batch_size=batch, policy_kwargs={"net_arch": [width, width]})
    model = me.train_agent("TD3", None, None, fill_steps, seed=0, progress=False, gamma=cfg.gamma,
                           n_envs=cfg.td3_envs, td3=td3, ppo=cfg.ppo)
    start = time.perf_counter()
    model.train(gradient_steps=updates, batch_size=batch)
    return {"batch_size": batch, "width": width, "ms_per_update": 1000 * (time.perf_counter() - start) / updates}


def td3_update_cost(settings=((256, 256), (128, 256), (64, 256), (256, 128)), updates: int = 300) -> list:
    """`_update_ms` for each (batch size, width): two copies at once (both cores busy), their mean kept."""
    from joblib import Parallel, delayed

    rows = Parallel(n_jobs=2)(delayed(_update_ms)((b, w, updates)) for b, w in settings for _ in range(2))
    return [{**a, "ms_per_update": (a["ms_per_update"] + b["ms_per_update"]) / 2}
            for a, b in zip(rows[::2], rows[1::2])]


def td3_ceiling(ms_per_update: float, transitions_per_update: int | None = None) -> float:
    """Env steps/s TD3 reaches if only its gradient steps took time: one per ``transitions_per_update``
    transitions (default `budgets.TD3_ENVS`: one gradient step per vectorised env step)."""
    from . import budgets

    return (transitions_per_update or budgets.TD3_ENVS) * 1000 / ms_per_update


def main(argv=None) -> float:
    """Print the env's steps/s (best wall-clock rate over the repeats) and return it."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="env steps per repeat (default 20000)")
    parser.add_argument("--repeats", type=int, default=3, help="repeats, the best is kept (default 3)")
    parser.add_argument("--td3-updates", action="store_true",
                        help="time TD3's gradient steps instead (td3_update_cost)")
    args = parser.parse_args(argv)
    if args.td3_updates:
        for row in td3_update_cost():
            print(f"TD3 batch {row['batch_size']}, {row['width']}-{row['width']} networks: "
                  f"{row['ms_per_update']:.1f} ms per gradient step -> at most "
                  f"{td3_ceiling(row['ms_per_update']):,.0f} env steps/s (target {TRAINING_TARGETS['TD3']:,})")
        return 0.0
    if args.repeats < 1:
        parser.error(f"--repeats must be >= 1, got {args.repeats}")
    if args.steps < 1:
        parser.error(f"--steps must be >= 1, got {args.steps}")
    run = measure_best(args.steps, args.repeats)
    for k, rep in enumerate(run["repeats"]):
        print(f"  repeat {k + 1}: {rep['steps']} steps, {rep['episodes']} episodes, {rep['wall_s']:.2f} s "
              f"wall -> {rep['steps_per_s']:,.0f} steps/s ({rep['cpu_steps_per_s']:,.0f} per CPU-second)")
    best = run["steps_per_s"]
    load, cpus = os.getloadavg()[0], os.cpu_count()
    print(f"MirNavEnv: {best:,.0f} env steps/s on one core (target >= 10,000: "
          f"{'met' if best >= 10_000 else 'NOT met'}); 1-min load average {load:.1f} on {cpus} CPUs"
          + (" (busy machine: the per-CPU-second rate is the env's own speed)" if load > cpus - 1 else ""))
    return best


if __name__ == "__main__":
    main()
