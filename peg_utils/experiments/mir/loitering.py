"""A test of the loitering explanation: the same agents on the PeGLearn reward shifted so that waiting costs.

Under the terminal-state rule (`peg_utils.rl.sb3.LearnedRewardVecEnv`) almost every state pays a positive
learned reward, so an agent that avoids the obstacles and never reaches the goal still collects a return
close to hi / (1 - gamma) from its time-outs: a survival bonus, against which a path to the goal, with
collisions on the way while it is learned, may not look better. The "centred" reward is R(s) - hi with the
range (lo - hi, 0): every step costs at least 0, the goal absorbs at 0 (the costs stop), a collision at
(lo - hi) / (1 - gamma). Its ordering of the states is the PeGLearn reward's own, only waiting no longer
pays. If the PeGLearn agents' time-outs come from the survival bonus, the centred agents reach the goal
more often and time out less.

A run is one (algorithm, seed) under notebook 03's Config, with the same fitted reward (same seed), curve
layouts, test layouts and settings as the PeGLearn run of that seed (`agents.run_agent`); it is saved as an
`agents.AgentRun` record with the reward kind ``"centred"``. Run:
``python -m peg_utils.experiments.mir.loitering [--algo TD3] [--seeds N]`` (records under
``results/03_mir_navigation/runs_centred/``, resumable).
"""

from __future__ import annotations

import argparse
import time

from peg_utils.io import ROOT

from . import agents as ma
from . import experiment as me

CACHE = ROOT / "results" / "03_mir_navigation" / "runs_centred"


def centred(reward_fn, hi: float):
    """``reward_fn`` minus ``hi``: the same ordering of states, every state worth at most 0."""
    def shifted(X):
        return reward_fn(X) - hi
    return shifted


def run_centred(job: tuple[str, int, me.Config]) -> dict:
    """Train and evaluate one (algorithm, seed) on the centred PeGLearn reward (module doc); its record."""
    import torch

    from peg_utils.rl.sb3 import SuccessCurve

    algo, seed, cfg = job
    torch.set_num_threads(1)
    res, (lo, hi) = ma.fit_reward(seed, cfg)
    reward, reward_range = centred(res.reward, hi), (lo - hi, 0.0)
    steps = cfg.ppo_steps if algo == "PPO" else cfg.td3_steps
    curve = SuccessCurve(me.MirNavEnv, steps, cfg.curve_points, cfg.curve_episodes, seed=ma.CURVE_SEED)
    start = time.perf_counter()
    policy = me.train_agent(algo, reward, reward_range, steps, seed=seed, progress=False, callback=curve,
                            gamma=cfg.gamma, n_envs=cfg.ppo_envs if algo == "PPO" else cfg.td3_envs,
                            td3=cfg.td3, ppo=cfg.ppo)
    seconds = time.perf_counter() - start - curve.seconds
    episodes = ma.evaluate_episodes(policy, cfg.episodes, reward_fn=reward, reward_range=reward_range,
                                    gamma=cfg.gamma)
    return ma.AgentRun(algo, "centred", seed, steps, ma.episodes_success(episodes), curve.points, seconds,
                       None, res.seconds, reward_range, episodes).record()


def run(cfg: me.Config, algo: str = "TD3", seeds: int | None = None, cache=CACHE, n_jobs: int | None = None,
        note: dict | None = None) -> list[ma.AgentRun]:
    """`run_centred` for ``seeds`` (default the Config's) seeds of ``algo``, resumable through ``cache``."""
    from peg_utils.rl.runs import run_parallel

    jobs = [(algo, seed, cfg) for seed in range(cfg.seeds if seeds is None else seeds)]
    records = run_parallel(run_centred, jobs, desc=f"{algo} centred", n_jobs=n_jobs, cache=cache, note=note)
    return [ma.AgentRun.from_record(r) for r in records]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", choices=("PPO", "TD3"), default="TD3")
    parser.add_argument("--seeds", type=int, default=None, help="seeds (default: the budget's)")
    args = parser.parse_args(argv)
    from peg_utils import repro

    runs = run(me.config(), args.algo, args.seeds, note={"commit": repro.stamp_commit()})
    for r in runs:
        print(r.agent, r.seed, r.success.rate, {k: r.episodes["outcome"].count(k) for k in ma.OUTCOMES})


if __name__ == "__main__":
    main()
