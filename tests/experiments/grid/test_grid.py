"""Grid world env (dynamics, P, terminals, BFS guarantee), STL scores of hand-built traces, demos I/O."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from peg_utils.experiments.grid import demos as dg
from peg_utils.experiments.grid.env import GridWorldEnv, bfs_distances, place_obstacles


def small_env(p=0.0, horizon=None):
    # 4x4, obstacles at (1, 1) and (2, 3): start (0, 0), goal (3, 3), T_goal = 6
    return GridWorldEnv(4, p, obstacles=[(1, 1), (2, 3)], horizon=horizon)


def test_transition_tensor_is_stochastic_and_terminals_absorb():
    env = GridWorldEnv(8, 0.3, seed=1)
    assert env.P.shape == (64, 4, 64)
    np.testing.assert_allclose(env.P.sum(axis=2), 1.0)
    for s in np.flatnonzero(env.terminal):
        np.testing.assert_array_equal(env.P[s, :, s], 1.0)
    # an interior free cell: intended move 1 - p, each other move p / 3
    s = next(s for s in range(64) if not env.terminal[s] and 0 < s // 8 < 7 and 0 < s % 8 < 7)
    for a in range(4):
        np.testing.assert_allclose(env.P[s, a, env.moves[s, a]], 0.7)
        others = [env.moves[s, b] for b in range(4) if b != a]
        np.testing.assert_allclose(env.P[s, a, others], 0.1)


def test_slip_frequency_matches_p():
    env = GridWorldEnv(8, 0.3, obstacles=[])
    env.reset(seed=0)
    centre, n = 3 * 8 + 3, 20_000
    moves = np.empty(n, dtype=int)
    for i in range(n):
        env.state, env.t = centre, 0
        _, _, _, _, info = env.step(2)
        moves[i] = info["move"]
    counts = np.bincount(moves, minlength=4) / n
    se = np.sqrt(0.3 * 0.7 / n)
    assert abs((moves != 2).mean() - 0.3) < 4 * se
    np.testing.assert_allclose(counts[[0, 1, 3]], 0.1, atol=4 * np.sqrt(0.1 * 0.9 / n))


def test_P_matches_sampled_transitions():
    env = GridWorldEnv(5, 0.4, obstacles=[(2, 2)])
    env.reset(seed=3)
    n = 8000
    for s, a in [(0, 2), (7, 1), (13, 3)]:
        hits = np.zeros(env.n_states)
        for _ in range(n):
            env.state, env.t = s, 0
            s2, *_ = env.step(a)
            hits[s2] += 1
        np.testing.assert_allclose(hits / n, env.P[s, a], atol=0.025)


def test_terminal_states_and_truncation():
    env = small_env(horizon=3)
    env.reset(seed=0)
    env.state = 3 * 4 + 2  # left of the goal
    s, reward, terminated, truncated, info = env.step(2)
    assert (s, reward, terminated, truncated, info["is_success"]) == (env.goal, 1.0, True, False, True)
    env.reset()
    s, reward, terminated, truncated, _ = env.step(1)  # down to (1, 0)
    s, reward, terminated, truncated, _ = env.step(2)  # right into the obstacle (1, 1)
    assert env.obstacle_mask[s] and terminated and reward == 0.0 and not truncated
    env.reset()
    outs = [env.step(3) for _ in range(3)]  # bump into the top wall three times
    assert [o[0] for o in outs] == [0, 0, 0]
    assert [o[3] for o in outs] == [False, False, True] and not any(o[2] for o in outs)
    with pytest.raises(ValueError, match="action"):
        env.step(4)


def test_small_env_geometry():
    env = small_env()
    assert env.T_goal == 6
    assert env.d_goal[env.start] == 6 and env.d_goal[env.goal] == 0
    assert env.d_obs[5] == 0 and env.d_obs[0] == 2 and env.d_obs[1] == 1


@settings(max_examples=30, deadline=None)
@given(size=st.integers(2, 12), density=st.floats(0.0, 0.45), seed=st.integers(0, 10_000))
def test_bfs_path_guarantee(size, density, seed):
    try:
        env = GridWorldEnv(size, 0.2, seed=seed, density=density)
    except ValueError as err:  # dense tiny grids may have no feasible layout in the draw budget
        assert "no layout" in str(err)
        return
    free = ~env.obstacle_mask.reshape(size, size)
    assert free[0, 0] and free[-1, -1]
    assert env.obstacle_mask.sum() == int(round(density * size * size))
    assert bfs_distances(free, (0, 0))[-1, -1] == env.T_goal >= 2 * (size - 1)


def test_blocked_and_bad_layouts_raise():
    with pytest.raises(ValueError, match="block"):
        GridWorldEnv(3, 0.1, obstacles=[(0, 1), (1, 0)])
    with pytest.raises(ValueError, match="start and goal"):
        GridWorldEnv(3, 0.1, obstacles=[(2, 2)])
    with pytest.raises(ValueError, match="slip"):
        GridWorldEnv(3, 1.0)
    with pytest.raises(ValueError, match="n_obstacles"):
        place_obstacles(3, 8, np.random.default_rng(0), (0, 0), (2, 2))


def test_layout_rebuilds_the_same_env():
    env = GridWorldEnv(8, 0.2, seed=4)
    again = GridWorldEnv(**env.layout())
    np.testing.assert_array_equal(env.P, again.P)
    assert env.T_goal == again.T_goal


def test_stl_scores_of_hand_built_trajectories():
    env = small_env()  # obstacles (1, 1) = 5 and (2, 3) = 11; T_goal = 6
    on_time = [0, 1, 2, 6, 10, 14, 15]  # along the top, down column 2: adjacent to both obstacles
    late = [0, 4, 8, 12, 8, 12, 13, 14, 15]  # down column 0 with a detour: 8 steps
    crash = [0, 1, 5]
    quit_early = [0, 0]  # bumps into the wall once and quits, 2 cells from both obstacles
    Z = dg.scores(env, [on_time, late, crash, quit_early]).to_numpy()
    np.testing.assert_allclose(Z, [
        [0.0, 1.0, 1.0],     # touches cells next to obstacles: min d_obs - 1 = 0
        [0.0, 1.0, -1.0],    # reaches the goal, but after T_goal = 6 steps it is still 2 cells away
        [-1.0, -3.0, -3.0],  # enters an obstacle (d_obs = 0), 4 cells from the goal at best
        [1.0, -5.0, -5.0],   # d_obs = 2 throughout, d_goal = 6
    ])


def test_careful_demonstrator_without_slips_is_optimal():
    env = small_env(p=0.0)
    states, actions = dg.demonstrate(env, dg.DEMONSTRATORS[0], np.random.default_rng(0))
    assert states[0] == env.start and states[-1] == env.goal
    assert len(actions) == env.T_goal == len(states) - 1
    steps = np.abs(np.diff(states.astype(int)))
    assert set(steps) <= {1, 4}


def test_demonstrations_are_valid_paths():
    demos = dg.generate(8, 0.4, rounds=2, seed=5)
    env = demos.env
    for s, a in zip(demos.states, demos.actions):
        assert s[0] == env.start and len(a) == len(s) - 1 <= env.horizon
        # every step is one of the four moves from the previous cell
        assert all(s2 in env.moves[s1] for s1, s2 in zip(s[:-1], s[1:]))
        assert not env.terminal[s[:-1]].any()
    assert demos.Z.shape == (16, 3)


def test_save_load_roundtrip_and_no_overwrite(tmp_path):
    demos = dg.generate(5, 0.2, rounds=1, seed=1)
    file = dg.save(demos, dg.path(5, 0.2, tmp_path))
    with pytest.raises(FileExistsError, match="--force"):
        dg.save(demos, file)
    back = dg.load(5, 0.2, tmp_path)
    assert back.demonstrators == demos.demonstrators
    for a, b in zip(back.states, demos.states):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(back.actions, demos.actions):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(back.Z.to_numpy(), demos.Z.to_numpy())
    np.testing.assert_array_equal(back.env.P, demos.env.P)


def test_main_refuses_to_overwrite(tmp_path, capsys):
    (tmp_path / "grid5_p0.2.npz").write_bytes(b"x")
    assert dg.main(["--out", str(tmp_path)]) == 1
    assert "--force" in capsys.readouterr().err
    assert (tmp_path / "grid5_p0.2.npz").read_bytes() == b"x"


def test_committed_demos_match_their_generator_and_scores():
    demos = dg.load(8, 0.2)
    assert len(demos.states) == dg.DEMOS_PER_GRID * dg.ROUNDS_MAIN
    np.testing.assert_allclose(demos.Z.to_numpy(), dg.scores(demos.env, demos.states).to_numpy())
    fresh = dg.generate(8, 0.2, rounds=1)
    for a, b in zip(demos.first(8).states, fresh.states):
        np.testing.assert_array_equal(a, b)
