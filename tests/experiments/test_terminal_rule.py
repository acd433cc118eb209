"""The terminal-state rule of every learned-reward env: a termination (goal, collision, leaving the
workspace) pays R(s_T) / (1 - gamma), the value of staying in s_T for ever; a time-limit truncation
pays R(s_T) and bootstraps. A constant reward of 1 makes the rule visible in the rewards."""

import numpy as np

from peg_utils.experiments.car2d import experiment as ce
from peg_utils.experiments.mir import experiment as me


def ones(X):
    return np.ones(len(X))


def run_until_done(venv, action, max_steps):
    """Step every sub-env with ``action`` until one is done; the rewards and infos of that step."""
    venv.reset()
    for _ in range(max_steps):
        _, rewards, dones, infos = venv.step(np.tile(action, (venv.num_envs, 1)).astype(np.float32))
        if dones.any():
            return rewards, dones, infos
    raise AssertionError(f"no episode ended in {max_steps} steps")


def check_rule(rewards, dones, infos, gamma):
    for r, done, info in zip(rewards, dones, infos):
        truncated = info.get("TimeLimit.truncated", False)
        expected = 1.0 / (1.0 - gamma) if done and not truncated else 1.0
        assert r == np.float32(expected), (r, done, info)
    return [info for done, info in zip(dones, infos) if done and not info.get("TimeLimit.truncated", False)]


def test_car2d_crashing_into_the_parked_car_is_absorbing():
    venv = ce.learned_env(ones, seed=0)
    rewards, dones, infos = run_until_done(venv, [1.0, 1.0, 0.0], 500)  # full throttle, straight ahead
    ended = check_rule(rewards, dones, infos, ce.PPO_KWARGS["gamma"])
    assert ended and {info["event"] for info in ended} <= {"collision", "goal", "left_workspace"}
    venv.close()


def test_mir_collision_is_absorbing_at_the_agents_gamma():
    for algo in ("PPO", "TD3"):
        venv = me.make_venv(algo, ones, seed=3)
        rewards, dones, infos = run_until_done(venv, [1.0, 0.0], 2_000)  # full speed ahead
        ended = check_rule(rewards, dones, infos, me.GAMMA)
        assert ended and all(info["collision"] or info["is_success"] for info in ended)
        venv.close()
