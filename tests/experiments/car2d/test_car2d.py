"""Tests of the 2-D car env, its demonstrations and the notebook-02 helpers."""

import json

import numpy as np
import pytest

from peg_utils.analysis import compare_edges
from peg_utils.experiments.car2d import demos as demos_car2d
from peg_utils.experiments.car2d import env as car2d
from peg_utils.experiments.car2d import experiment as ce
from peg_utils.peglearn import learn_graph


def quiet_env(**kw):
    return car2d.Car2DEnv(noise_std=0.0, start_jitter=0.0, **kw)


# ---- dynamics -----------------------------------------------------------------------------------

def test_one_step_matches_the_hand_computed_euler_step():
    env = quiet_env()
    env.reset(options={"state": (5.0, 6.0, 0.3, 2.0, 0.1)})
    obs, reward, terminated, truncated, info = env.step([0.5, 1.0, -0.4])
    # u1 = 0.5 * 2 = 1, gear +1, u3 = -0.4 rad/s; dt = 0.1
    xdot, ydot, thetadot, vdot = 2 * np.cos(0.3), 2 * np.sin(0.3), 2 * np.tan(0.1), 1.0
    expected = [5 + 0.1 * xdot, 6 + 0.1 * ydot, 0.3 + 0.1 * thetadot, 2.1, xdot, ydot, thetadot, vdot]
    np.testing.assert_allclose(obs, expected, rtol=1e-6)
    assert info["psi"] == pytest.approx(0.1 - 0.04)
    assert (reward, terminated, truncated, info["event"]) == (0.0, False, False, None)


def test_reverse_gear_decelerates_and_limits_clip():
    env = quiet_env()
    env.reset(options={"state": (5.0, 6.0, 0.0, 0.1, 0.49)})
    obs, *_, info = env.step([1.0, -1.0, 1.0])
    assert obs[7] == pytest.approx(-car2d.A_MAX)  # v' = u1 u2 = 2 * (-1)
    assert obs[3] == pytest.approx(0.1 - 0.1 * car2d.A_MAX)
    assert info["psi"] == pytest.approx(car2d.PSI_MAX)  # 0.49 + 0.1 clipped to 0.5
    env.reset(options={"state": (5.0, 6.0, 0.0, car2d.V_MAX, 0.0)})
    obs, *_ = env.step([5.0, 1.0, 0.0])  # action clipped to 1, speed clipped to V_MAX
    assert obs[3] == pytest.approx(car2d.V_MAX) and obs[7] == pytest.approx(car2d.A_MAX)


def test_heading_is_wrapped_to_pi():
    env = quiet_env()
    env.reset(options={"state": (5.0, 6.0, np.pi - 0.01, 4.0, 0.5)})
    obs, *_ = env.step([0.0, 1.0, 0.0])
    assert -np.pi < obs[2] < 0  # pi - 0.01 + 0.1 * 4 tan(0.5) wraps round


def rollout(env, seed, steps=40):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, *_ = env.step([0.6, 1.0, 0.2])
        out.append(obs)
    return np.array(out)


def test_noise_off_is_deterministic_whatever_the_seed():
    np.testing.assert_array_equal(rollout(quiet_env(), 1), rollout(quiet_env(), 2))


def test_noise_on_is_seeded():
    a, b, c = (rollout(car2d.Car2DEnv(), s) for s in (3, 3, 4))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    # the noise enters x' and y' with the configured std
    env = car2d.Car2DEnv(noise_std=0.5, start_jitter=0.0)
    env.reset(seed=0, options={"state": (15.0, 20.0, 0.0, 0.0, 0.0)})
    rates = np.array([env.step([0.0, 1.0, 0.0])[0][4:6] for _ in range(2000)])
    np.testing.assert_allclose(rates.std(axis=0), 0.5, rtol=0.08)


@pytest.mark.parametrize("state, event, reward", [
    ((24.95, 6.0, 0.0, 1.0, 0.0), "goal", 1.0),
    ((10.95, 6.0, 0.0, 1.0, 0.0), "collision", -1.0),
    ((29.95, 20.0, 0.0, 1.0, 0.0), "left_workspace", -1.0),
    ((5.0, 0.05, -np.pi / 2, 1.0, 0.0), "left_workspace", -1.0),
])
def test_termination_events(state, event, reward):
    env = quiet_env()
    env.reset(options={"state": state})
    _, r, terminated, truncated, info = env.step([0.0, 1.0, 0.0])
    assert (info["event"], r, terminated, truncated) == (event, reward, True, False)
    assert info["is_success"] == (event == "goal")


def test_truncation_at_the_horizon():
    env = quiet_env(horizon=5)
    env.reset()
    flags = [env.step([-1.0, 1.0, 0.0])[2:4] for _ in range(5)]  # braking at rest: stays put
    assert flags == [(False, False)] * 4 + [(False, True)]


@pytest.mark.parametrize("kw", [{"noise_std": -1.0}, {"start_jitter": np.nan}, {"horizon": 0}, {"horizon": 2.5}])
def test_env_rejects_bad_parameters(kw):
    with pytest.raises(ValueError):
        car2d.Car2DEnv(**kw)


def test_reset_rejects_a_malformed_state():
    with pytest.raises(ValueError, match="options"):
        quiet_env().reset(options={"state": (1.0, 2.0)})


def test_distances_are_vectorised_and_zero_inside():
    pts = np.array([[14.0, 6.0], [18.0, 6.0], [19.0, 11.0], [26.0, 9.0]])
    np.testing.assert_allclose(car2d.obstacle_distance(pts), [0.0, 2.0, np.hypot(3, 3), np.hypot(10, 1)])
    np.testing.assert_allclose(car2d.goal_distance(pts), [12.0, 8.0, np.hypot(7, 5), 3.0])
    np.testing.assert_array_equal(car2d.in_workspace([[0, 0], [30, 25], [-0.1, 3], [3, 25.1]]),
                                  [True, True, False, False])


def test_safe_path_length_by_hand():
    # symmetric layout: each end is 10 right/left and 2 below the top corners; tangent sqrt(104 - 9),
    # arc from the tangent point to the top of the corner circle, plus the 4-unit top side
    dist = np.hypot(10, 2)
    touch = np.arctan2(-2, -10) % (2 * np.pi) - np.arccos(3 / dist)  # upper tangent point, about 118 deg
    expected = 4 + 2 * (np.sqrt(dist ** 2 - 9) + 3 * (touch - np.pi / 2))
    assert car2d.safe_path_length() == pytest.approx(expected)
    assert car2d.safe_path_length() > np.hypot(*np.subtract(car2d.GOAL_CENTER, car2d.START[:2]))


def test_draw_layout_returns_axes():
    import matplotlib

    matplotlib.use("Agg")
    ax = car2d.draw_layout(title="t")
    assert ax.get_title() == "t" and len(ax.patches) >= 4


# ---- demonstrations -----------------------------------------------------------------------------

def test_committed_demos_are_six_good_and_two_bad_with_the_recorded_outcomes():
    demos = demos_car2d.load_demos()
    assert [d.attrs["label"] for d in demos] == ["good"] * 6 + ["bad"] * 2
    assert [d.attrs["event"] for d in demos] == ["goal"] * 6 + ["collision", "left_workspace"]
    for d in demos:
        assert list(d.columns) == ["t", *demos_car2d.COLUMNS]
        np.testing.assert_allclose(np.diff(d["t"]), car2d.DT, atol=1e-9)


def test_generation_is_deterministic_and_matches_the_committed_files():
    fresh = demos_car2d.generate()
    again = demos_car2d.generate()
    committed = demos_car2d.load_demos()
    for a, b, c in zip(fresh, again, committed, strict=True):
        np.testing.assert_array_equal(a.to_numpy(), b.to_numpy())
        np.testing.assert_allclose(a.to_numpy(dtype=float), c.to_numpy(dtype=float), rtol=1e-5, atol=1e-5)


def test_cli_refuses_to_overwrite_without_force(tmp_path, capsys):
    assert demos_car2d.main(["--out", str(tmp_path)]) == 0
    meta = json.loads((tmp_path / "demos.json").read_text())
    assert meta["dt"] == car2d.DT and len(meta["styles"]) == 8
    before = (tmp_path / "demo_0.csv").read_text()
    assert demos_car2d.main(["--out", str(tmp_path)]) == 1
    assert "--force" in capsys.readouterr().err
    assert demos_car2d.main(["--out", str(tmp_path), "--force"]) == 0
    assert (tmp_path / "demo_0.csv").read_text() == before


def test_load_demos_names_the_fix_when_missing(tmp_path):
    with pytest.raises(FileNotFoundError, match="peg_utils.demos car2d"):
        demos_car2d.load_demos(tmp_path)


# ---- specs, scores and the learned DAG (regression on the committed demos) ----------------------

def test_deadline_is_the_shortest_lawful_drive():
    t = car2d.safe_path_length() / ce.V_REF + ce.V_REF / (2 * car2d.A_MAX)
    assert ce.T_FAST == pytest.approx(np.ceil(t / car2d.DT) * car2d.DT)
    assert ce.T_FAST == 9.6


def test_scores_match_the_committed_table_and_phi4_never_beats_phi1():
    import pandas as pd

    demos = demos_car2d.load_demos()
    raw, Z = ce.score_demos(demos, names=[d.attrs["name"] for d in demos])
    table = pd.read_csv(demos_car2d.DEMO_DIR / "scores.csv", index_col="demo")
    np.testing.assert_allclose(raw.to_numpy(), table[[f"{s}_raw" for s in ce.SPEC_NAMES]].to_numpy(), atol=1e-3)
    np.testing.assert_allclose(Z.to_numpy(), np.tanh(raw.to_numpy()))
    assert (raw["phi4"] <= raw["phi1"] + 1e-12).all()  # a deadline can only lower the goal's robustness
    assert (raw.loc[["bad_clip"], "phi2"] < 0).all() and (raw.loc[["bad_offroad"], "phi3"] < 0).all()


def literal_alg12_edges(Z, eps):
    """Alg. 1 + Alg. 2 transcribed loop by loop: an independent derivation of the learned edges."""
    Z = np.asarray(Z, dtype=float)
    m, n = Z.shape
    G = np.zeros((n, n))
    for row in Z:
        for i in range(n):
            for j in range(n):
                d = row[i] - row[j]
                if d > 0 and d >= eps - 1e-9:
                    G[i, j] += d / m
    net = np.maximum(G - G.T, 0.0)
    return {(ce.SPEC_NAMES[i], ce.SPEC_NAMES[j]) for i, j in zip(*np.nonzero(net >= eps - 1e-9)) if net[i, j] > 0}


def test_learned_dag_from_the_committed_demos():
    """The DAG notebook 02 reports, derived again by the literal loop; and its comparison with the
    paper's DAG: 3 edges matched (the three "phi4 last" edges), 2 reversed (phi2 and phi3 above
    phi1), 1 extra (phi3 -> phi2, a pair the paper leaves unordered)."""
    demos = demos_car2d.load_demos()
    _, Z = ce.score_demos(demos)
    graph = learn_graph(Z, eps=ce.EPS)
    assert graph.edge_set() == literal_alg12_edges(Z, ce.EPS)
    assert {("phi1", "phi4"), ("phi2", "phi4"), ("phi3", "phi4")} <= graph.edge_set()  # phi4 <= phi1 always
    cmp = compare_edges(graph, ce.PAPER_GRAPH)
    assert (cmp["matched"], cmp["reversed"], cmp["missing"], cmp["extra"]) == (3, 2, 0, 1)
    assert cmp["reversed_list"] == [("phi1", "phi2"), ("phi1", "phi3")] and cmp["extra_list"] == [("phi3", "phi2")]


def test_user_and_paper_graphs_are_the_stated_dags():
    assert ce.USER_GRAPH.edge_set() == set(ce.USER_EDGES) and ce.PAPER_GRAPH.edge_set() == set(ce.PAPER_EDGES)
    assert ce.USER_GRAPH.weights.tolist() == [2, 4, 4, 1]  # phi2, phi3 roots; phi1 below both; phi4 last


def test_reward_map_grid_and_rank_correlation():
    S, extent = ce.map_states(nx=4, ny=3)
    assert S.shape == (12, 8) and extent == car2d.WORKSPACE
    assert S[:, 0].reshape(3, 4)[0].tolist() == [0.0, 10.0, 20.0, 30.0]
    assert S[:, 1].reshape(3, 4)[:, 0].tolist() == [0, 12.5, 25]
    np.testing.assert_array_equal(S[:, 3], ce.MAP_FIXED["v"])
    values, _ = ce.reward_map(lambda X: X[:, 0] + 2 * X[:, 1], nx=4, ny=3)
    assert values.shape == (3, 4) and values[2, 3] == 80.0
    assert ce.rank_correlation(values, values ** 3) == pytest.approx(1.0)
    assert ce.rank_correlation(values, -values) == pytest.approx(-1.0)
    with pytest.raises(ValueError, match="differ"):
        ce.rank_correlation(values, values[:2])
