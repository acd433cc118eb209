"""Notebook 03's budgets: the `experiment.Config` of each ("fast", "full", "paper") and the fixed settings
they share, the paper's taken from `peg_utils.paper`.

A setting reaches a run only through its Config, which is part of the name of the run's saved record
(`peg_utils.rl.runs.job_key`). This module is therefore outside the code that a record's code hash covers
(`agents` and what it imports): resizing one budget, or adding one, leaves the saved runs of the others
valid, and a changed setting still names new records because it changes the Config.
"""

from __future__ import annotations

from peg_utils import paper
from peg_utils.io import select_config

from .experiment import EPS, SCALES, Config

_D4PG = {name: value.value for name, value in paper.MIR_D4PG.items()}

#: Discount of PPO, TD3 and the learned-reward env's terminal rule: D4PG's (and sb3's PPO default).
GAMMA = _D4PG["gamma"]
#: Envs per agent and PPO's settings beyond sb3's defaults (gamma is the Config's own field): the
#: pilots' choice (`pilots`, results/03_mir_navigation/pilots.csv): PPO with 16 envs x 512 steps per
#: rollout (8192, as sb3's default 4 x 2048) and minibatches of 512. TD3 with D4PG's 5 actors as envs,
#: one gradient step per 5 transitions: at 100k steps neither 5 nor 10 envs learned in the pilots, 10
#: envs at 150k steps reached 0.02 (expert) and 0.19 (PeGLearn) over 5 seeds, and the one earlier run
#: with 5 envs reached 0.75 and 0.91 at 300k steps (archive_single_seed_run.csv), so the full budget
#: is 300k steps at 5 envs.
PPO_ENVS, TD3_ENVS = 16, _D4PG["actors"]
PPO_KWARGS: dict = {"batch_size": 512, "n_steps": 512}
#: TD3 standing in for D4PG, with D4PG's table where TD3 has the knob (sb3's ``n_steps``: n-step returns).
TD3_KWARGS = {"learning_rate": _D4PG["learning_rate"], "batch_size": _D4PG["batch_size"], "n_steps": _D4PG["n_step"],
              "policy_kwargs": {"net_arch": list(_D4PG["mlp"])}}
ACTION_NOISE = _D4PG["exploration_noise"]
#: The reward MLP's hidden widths (the paper's 2 x 512).
REWARD_HIDDEN = paper.MIR_REWARD_HIDDEN.value
PAPER_STEPS = paper.MIR_TRAINING_STEPS.value


def _config(**sizes) -> Config:
    """A budget's Config: ``sizes`` over the fixed settings above."""
    fixed = {"eps": EPS, "scales": dict(SCALES), "reward_hidden": REWARD_HIDDEN, "gamma": GAMMA,
             "ppo_envs": PPO_ENVS, "td3_envs": TD3_ENVS, "ppo": dict(PPO_KWARGS),
             "td3": dict(TD3_KWARGS, action_noise=ACTION_NOISE)}
    return Config(**{**fixed, **sizes})


#: ``paper``: the paper's 3e6 PPO steps; its D4PG ran "under similar training conditions", so 3e6 too.
#: ``full``'s PPO budget is twice the 800k steps whose curves still rose by 0.11-0.17 over their last 30%.
#: ``fast`` is a smoke test of every step (CI): a small reward MLP, 2 test layouts, 250 TD3 steps and one
#: PPO rollout of 16 envs x 64 steps (1,024 steps) instead of the pilots' 16 x 512, so that a run does not
#: collect eight times its budget; it learns nothing, and is not meant to.
CONFIGS = {"fast": _config(ppo_steps=1_024, td3_steps=250, max_epochs=1, episodes=2, bench_steps=3_000, seeds=2,
                           curve_points=2, curve_episodes=1, reward_hidden=(64, 64),
                           ppo=dict(PPO_KWARGS, n_steps=64)),
           "full": _config(ppo_steps=1_600_000, td3_steps=300_000, max_epochs=15, episodes=100, bench_steps=20_000,
                           seeds=5),
           "paper": _config(ppo_steps=PAPER_STEPS, td3_steps=PAPER_STEPS, max_epochs=15, episodes=100,
                            bench_steps=20_000, seeds=5)}


def config(budget: str | None = None) -> Config:
    """The configuration of a budget ("fast", "full" or "paper"; default the current PEG_BUDGET)."""
    return select_config(CONFIGS, budget)
