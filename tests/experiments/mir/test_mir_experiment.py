"""MiR100 experiment: specs on hand-built traces, the learned-reward VecEnv on MirNavEnv, demos schema."""

import math

import numpy as np
import pytest

from peg_utils.experiments.mir import budgets
from peg_utils.experiments.mir import demos as demos_mir
from peg_utils.experiments.mir import env as mir_env
from peg_utils.experiments.mir import experiment as me
from peg_utils.experiments.mir.env import DT, MirNavEnv
from peg_utils.rl.sb3 import LearnedRewardVecEnv


def states(p, v=0.3, w=0.2, lidar=1.0):
    """(L, 20) states with the given goal distances and constant (or per-step) v, w, lidar."""
    p = np.asarray(p, dtype=float)
    s = np.zeros((len(p), 20))
    s[:, 0], s[:, 2], s[:, 3] = p, v, w
    s[:, 4:] = np.broadcast_to(np.asarray(lidar, dtype=float).reshape(-1, 1), (len(p), 16))
    return s


#: Three cubes on the room's centre line; a robot at rest near the -y wall, heading +x, is clear of them.
CUBES = np.array([[-2.0, 0.0, 0.0], [0.0, 0.0, 0.3], [2.0, 0.0, 0.0]])
PARKED = (0.0, -3.0, 0.0)


def demo(p, v=0.3, w=0.2, pose=None, outcome="success"):
    """A demonstration dict (as `demos.load_demos` gives) with the robot parked at PARKED unless ``pose``."""
    s = states(p, v, w)
    pose = np.tile(PARKED, (len(s), 1)) if pose is None else np.asarray(pose, dtype=float)
    return {"states": s, "pose": pose, "obstacles": CUBES, "outcome": outcome}


SPECS = {s.name: s for s in me.make_specs(2.0, 4.0)}


def rho(name, d):
    return SPECS[name].robustness(me.trace(d), dt=DT)


def test_goal_and_time_specs():
    approach = demo(np.linspace(3.0, 0.15, 31))  # at the goal at t = 3.0 s
    assert rho("phi_g", approach) == pytest.approx(0.2 - 0.15)
    assert rho("phi_t", approach) == pytest.approx(0.05)  # in [2, 4] s and 5 cm inside the tolerance
    late = demo(np.linspace(3.0, 0.15, 51))  # arrives at t = 5 s > T_max
    assert rho("phi_g", late) == pytest.approx(0.05)
    assert rho("phi_t", late) < 0
    never = demo(np.full(61, 1.2))  # a time-out 1 m short of the tolerance
    assert rho("phi_g", never) == pytest.approx(-1.0)
    assert rho("phi_t", never) == pytest.approx(-1.0)


def test_speed_and_safety_specs():
    d = demo(np.full(5, 2.0), v=[0.1, 0.5, -0.4, 0.2, 0.0], w=[0.0, 0.7, -1.2, 0.3, 0.0])
    assert rho("phi_v", d) == pytest.approx(1.0 - 0.5)
    assert rho("phi_w", d) == pytest.approx(1.5 - 1.2)
    parked = mir_env.safety_clearance(*PARKED, CUBES)
    assert parked > 0 and rho("phi_s", d) == pytest.approx(parked)


def test_phi_s_reads_the_clearance_of_the_poses_not_the_observed_beams():
    """Driving +y towards the middle cube until a corner is ~0.39 m from its centre: robo-gym's corner
    rule fires (the env reports a collision) while the 16 observed beams, all set to 5 m here, see nothing."""
    ys = np.linspace(-2.0, -0.78, 13)
    path = np.column_stack([np.full_like(ys, 0.5), ys, np.full_like(ys, np.pi / 2)])
    d = demo(np.full(len(ys), 2.0), pose=path)
    d["states"][:, 4:] = 5.0
    clearance = [mir_env.safety_clearance(x, y, yaw, CUBES) for x, y, yaw in path]
    assert rho("phi_s", d) == pytest.approx(min(clearance)) and -0.02 < min(clearance) < 0 < clearance[0]
    env = MirNavEnv()
    env.reset(options={"start_pose": tuple(path[-1]), "goal": (0.0, 3.0), "obstacles": CUBES})
    assert env.collided()
    env.close()


def test_time_limits_and_bad_input():
    t_min, t_max = me.time_limits([10.0, 12.0, 14.0])
    assert (t_min, t_max) == (8.0, 16.0)
    assert me.time_limits([1.0, 9.0])[0] == 0.0  # T_min floored at 0
    with pytest.raises(ValueError, match="durations"):
        me.time_limits([5.0])
    with pytest.raises(ValueError, match="t_min"):
        me.make_specs(5.0, 3.0)
    with pytest.raises(ValueError, match=r"\(L, 20\)"):
        me.trace({"states": np.zeros((4, 19)), "pose": np.zeros((4, 3)), "obstacles": CUBES})
    with pytest.raises(ValueError, match="pose"):
        me.trace({"states": np.zeros((4, 20)), "pose": np.zeros((3, 3)), "obstacles": CUBES})
    with pytest.raises(ValueError, match="algo"):
        cfg = budgets.config("fast")
        me.train_agent("SAC", None, None, 10, gamma=cfg.gamma, n_envs=1, td3=cfg.td3, ppo=cfg.ppo)


def test_score_demos_normalises_with_the_spec_scales():
    ys = np.linspace(-2.0, -0.78, 61)
    crash = np.column_stack([np.full_like(ys, 0.5), ys, np.full_like(ys, np.pi / 2)])
    demos = [demo(np.linspace(3.0, 0.15, 31)), demo(np.full(61, 1.2), pose=crash, outcome="collision")]
    raw, Z = me.score_demos(demos, list(SPECS.values()))
    assert list(raw.columns) == list(me.SPEC_NAMES)
    expected = np.tanh(raw.to_numpy() / np.array([me.SCALES[c] for c in raw.columns]))
    np.testing.assert_allclose(Z.to_numpy(), expected)
    assert (Z.loc[0] > 0).all() and Z.loc[1, "phi_s"] < 0
    assert me.demo_durations(demos).tolist() == [pytest.approx(3.0)]


def test_no_committed_collision_demonstration_is_rated_safe():
    """phi_s < 0 on every demonstration that ended in a collision, > 0 on every other one."""
    demos = demos_mir.load_demos()
    raw, _ = me.score_demos(demos, me.make_specs(*me.time_limits(me.demo_durations(demos))))
    collided = np.array([d["outcome"] == "collision" for d in demos])
    assert collided.sum() == 12
    assert (raw["phi_s"].to_numpy()[collided] < 0).all() and (raw["phi_s"].to_numpy()[~collided] > 0).all()


def test_learned_reward_venv_batches_and_uses_terminal_observations():
    from stable_baselines3.common.env_util import make_vec_env

    calls = []

    def reward_fn(X):
        calls.append(np.array(X))
        return X[:, 0].astype(float)  # the goal distance of the state reached

    venv = LearnedRewardVecEnv(make_vec_env(lambda: MirNavEnv(max_steps=3), n_envs=2, seed=7), reward_fn, 0.99,
                               (-100.0, 100.0))
    venv.reset()
    for _step in range(3):
        obs, rewards, dones, infos = venv.step(np.zeros((2, 2), dtype=np.float32))
        assert calls[-1].shape == (2, 20)  # one batched call per step
        assert all("true_reward" in info for info in infos)
    assert dones.all()  # truncated at step 3: not absorbing, rewarded for where the episode ended
    ends = np.array([info["terminal_observation"][0] for info in infos])
    np.testing.assert_allclose(rewards, ends, rtol=1e-6)
    assert not np.allclose(ends, obs[:, 0])  # the auto-reset start is a new layout
    assert len(calls) == 3
    venv.close()


def test_make_venv_wraps_the_learned_reward_only():
    fn = lambda X: np.zeros(len(X))  # noqa: E731
    venv = me.make_venv("TD3", fn, (-1.0, 1.0), n_envs=3, gamma=0.9)
    assert isinstance(venv, LearnedRewardVecEnv) and venv.num_envs == 3
    assert venv.gamma == 0.9 and venv.reward_range == (-1.0, 1.0)
    venv.close()
    plain = me.make_venv("PPO", n_envs=2, gamma=0.9)
    assert not isinstance(plain, LearnedRewardVecEnv) and plain.num_envs == 2
    plain.close()


def test_reward_maps_mask_collisions_and_show_the_expert_potential():
    layout = me.map_layout(seed=3)
    maps = me.reward_maps(lambda X: X[:, 1].astype(float), layout, nx=6, ny=7)
    free = maps["free"]
    assert maps["learned"].shape == (7, 6) and free.any() and not free.all()  # walls are near the border
    assert np.isnan(maps["learned"][~free]).all() and np.isnan(maps["expert"][~free]).all()
    states_, _, extent = me.map_states(layout, nx=6, ny=7)
    np.testing.assert_allclose(maps["expert"][free], -50.0 * states_[..., 0][free], rtol=1e-6)
    assert np.all(states_[..., 2:4] == 0)  # at rest
    x0, x1, y0, y1 = extent
    p_corner = math.hypot(layout["goal"][0] - x0, layout["goal"][1] - y0)
    assert states_[0, 0, 0] == pytest.approx(p_corner, abs=1e-4)


def test_demos_save_load_round_trip_and_no_overwrite(tmp_path):
    env = MirNavEnv(max_steps=4)
    still = type("Still", (), {"predict": lambda self, obs, deterministic: (np.zeros(2), None)})()
    demo = demos_mir.rollout(still, env, seed=1)
    env.close()
    demo["checkpoint_steps"] = 10
    demos_mir.save([demo], tmp_path, {"note": "test"})
    with pytest.raises(FileExistsError, match="--force"):
        demos_mir.save([demo], tmp_path, {})
    (back,) = demos_mir.load_demos(tmp_path)
    assert back["outcome"] == "max_steps_exceeded" and back["states"].shape == (5, 20)
    assert back["actions"].shape == (4, 2) and back["pose"].shape == (5, 3)
    np.testing.assert_allclose(back["time"], np.arange(5) * DT, atol=1e-6)


def test_committed_demos_schema():
    demos = demos_mir.load_demos()
    outcomes = [d["outcome"] for d in demos]
    assert len(demos) == 30 and outcomes.count("success") == 15
    assert set(outcomes) <= {"success", "collision", "max_steps_exceeded"}
    for d in demos:
        L = len(d["states"])
        assert d["states"].dtype == np.float32 and d["states"].shape == (L, 20)
        assert d["actions"].shape == (L - 1, 2) and np.abs(d["actions"]).max() <= 1.0
        assert d["obstacles"].shape == (3, 3) and d["goal"].shape == (2,)
        assert (d["outcome"] == "success") == (d["states"][-1, 0] < 0.2)
    size = sum(p.stat().st_size for p in demos_mir.DEMO_DIR.iterdir())
    assert size < 3_000_000
