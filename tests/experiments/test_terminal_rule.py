"""The terminal-state rule is the same in every learned-reward env (2-D car, MiR): per-step rewards are
clipped to the demonstrated range (lo, hi); a success absorbs at hi / (1 - gamma), any other termination
(collision, leaving the workspace) at lo / (1 - gamma); a time-limit truncation pays the clipped reward.
A constant learned reward of 1 with range (-0.5, 0.8) makes every case visible in the rewards."""

import numpy as np

from peg_utils.experiments.car2d import experiment as ce
from peg_utils.experiments.mir import budgets
from peg_utils.experiments.mir import experiment as me

RANGE = (-0.5, 0.8)


def ones(X):
    return np.ones(len(X))


def run_until_done(venv, action, max_steps):
    """Step every sub-env with ``action`` until one is done; the rewards and infos of that step."""
    venv.reset()
    for _ in range(max_steps):
        _, rewards, dones, infos = venv.step(np.tile(action, (venv.num_envs, 1)).astype(np.float32))
        assert (rewards[~dones] == np.float32(RANGE[1])).all()  # 1 clipped to hi on every ordinary step
        if dones.any():
            return rewards, dones, infos
    raise AssertionError(f"no episode ended in {max_steps} steps")


def check_rule(rewards, dones, infos, gamma, success_key):
    lo, hi = RANGE
    for r, done, info in zip(rewards, dones, infos):
        if done and not info.get("TimeLimit.truncated", False):
            expected = (hi if info[success_key] else lo) / (1.0 - gamma)
        else:
            expected = hi
        assert r == np.float32(expected), (r, done, info)
    return [info for done, info in zip(dones, infos) if done and not info.get("TimeLimit.truncated", False)]


def test_car2d_crashing_into_the_parked_car_pays_the_worst_demonstrated_reward_for_ever():
    venv = ce.learned_env(ones, RANGE, seed=0)
    rewards, dones, infos = run_until_done(venv, [1.0, 1.0, 0.0], 500)  # full throttle, straight ahead
    ended = check_rule(rewards, dones, infos, ce.PPO_KWARGS["gamma"], "is_success")
    assert ended and {info["event"] for info in ended} <= {"collision", "left_workspace"}
    assert all(r < 0 for r, d in zip(rewards, dones) if d)
    venv.close()


def test_mir_collision_pays_the_worst_demonstrated_reward_at_the_agents_gamma():
    for algo in ("PPO", "TD3"):
        cfg = budgets.config("full")
        venv = me.make_venv(algo, ones, RANGE, seed=3, gamma=cfg.gamma,
                            n_envs=cfg.ppo_envs if algo == "PPO" else cfg.td3_envs)
        rewards, dones, infos = run_until_done(venv, [1.0, 0.0], 2_000)  # full speed ahead
        ended = check_rule(rewards, dones, infos, cfg.gamma, "is_success")
        assert ended and all(info["collision"] or info["is_success"] for info in ended)
        venv.close()
