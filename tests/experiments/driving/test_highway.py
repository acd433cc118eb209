"""Tests for the highway simulator (signals on hand-built scenes, kinematics) and the driving demos."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from peg_utils.experiments.driving import demos as dd
from peg_utils.experiments.driving.env import (
    DT,
    LANE_WIDTH,
    NO_LEAD_GAP,
    SAFE_DISTANCE,
    SPEED_LIMIT,
    VEHICLE_LENGTH,
    HighwayEnv,
    Vehicle,
    lane_centre,
    lane_of,
    lead_vehicle,
)
from peg_utils.peglearn import learn_graph

CENTRE = float(lane_centre(1))


def scene(gap=None, lane=1, ego=(0.0, CENTRE, 0.0, 25.0), v_lead=25.0, **kw):
    """An env reset to a hand-built scene: optionally one vehicle ``gap`` m ahead (bumper to bumper)."""
    env = HighwayEnv(**kw)
    traffic = [] if gap is None else [Vehicle(lane, ego[0] + gap + VEHICLE_LENGTH, v_lead)]
    env.reset(seed=0, options={"ego": ego, "traffic": traffic})
    return env


# --- signals on hand-built scenes --------------------------------------------------------------


def test_lane_signals_of_an_offset_and_turned_ego():
    sig = scene(ego=(0.0, CENTRE - 0.4, 0.1, 20.0)).signals()
    assert sig["d_lane"] == pytest.approx(0.4)
    assert sig["heading_error"] == pytest.approx(0.1)
    assert sig["speed"] == 20.0 and sig["safety_flag"] == 0.0


def test_heading_error_is_wrapped():
    assert scene(ego=(0.0, CENTRE, 2 * np.pi - 0.05, 20.0)).signals()["heading_error"] == pytest.approx(-0.05)


@pytest.mark.parametrize("gap, flag", [(5.0, 1), (14.9, 1), (15.0, 0), (40.0, 0)])
def test_safety_flag_by_gap_to_the_lead(gap, flag):
    env = scene(gap=gap)
    assert env.lead()[0] == pytest.approx(gap)
    assert env.signals()["safety_flag"] == flag


def test_vehicles_in_other_lanes_or_behind_do_not_raise_the_flag():
    assert scene(gap=5.0, lane=0).signals()["safety_flag"] == 0
    assert scene(gap=5.0, lane=2).signals()["safety_flag"] == 0
    assert scene(gap=-20.0).signals()["safety_flag"] == 0          # behind the ego
    assert scene().lead() == (NO_LEAD_GAP, 25.0)


def test_the_flag_follows_the_lane_the_ego_occupies():
    """Drifted into lane 2 behind a close car: flagged, although the target lane is 1."""
    env = scene(gap=8.0, lane=2, ego=(0.0, float(lane_centre(2)), 0.0, 25.0))
    assert env.signals() == pytest.approx({"d_lane": LANE_WIDTH, "heading_error": 0.0, "speed": 25.0,
                                           "safety_flag": 1.0})


def test_lead_vehicle_picks_the_nearest_ahead_in_lane():
    gap, k = lead_vehicle(0.0, CENTRE, [50.0, 30.0, 20.0, -5.0], [1, 1, 0, 1], n_lanes=3)
    assert k == 1 and gap == pytest.approx(30.0 - VEHICLE_LENGTH)


@settings(deadline=None, max_examples=50)
@given(st.floats(0.0, 3 * LANE_WIDTH), st.floats(-4.0, 4.0), st.floats(0.0, 40.0))
def test_signals_property(y, psi, v):
    sig = scene(ego=(0.0, y, psi, v)).signals()
    assert sig["d_lane"] == pytest.approx(abs(y - CENTRE))
    assert -np.pi < sig["heading_error"] <= np.pi
    assert np.cos(sig["heading_error"]) == pytest.approx(np.cos(psi), abs=1e-9)
    assert lane_of(y, 3) == min(int(y // LANE_WIDTH), 2)


# --- kinematics, termination, seeding ------------------------------------------------------------


def test_straight_drive_and_braking_to_a_stop():
    env = scene(ego=(0.0, CENTRE, 0.0, 20.0))
    obs, reward, terminated, truncated, info = env.step([0.0, 2.0])
    assert info["x"] == pytest.approx(20.0 * DT) and info["y"] == pytest.approx(CENTRE)
    assert obs[2] == pytest.approx(20.2) and reward == 0.0 and not terminated and not truncated
    env = scene(ego=(0.0, CENTRE, 0.0, 0.3))
    env.step([0.0, -8.0])
    assert env.signals()["speed"] == 0.0


def test_steering_turns_left_and_actions_are_clipped():
    env = scene(ego=(0.0, CENTRE, 0.0, 20.0))
    env.step([5.0, 0.0])   # clipped to MAX_STEER = 0.5 rad
    assert env.state[2] == pytest.approx(20.0 / 2.8 * np.tan(0.5) * DT)
    for _ in range(5):
        env.step([0.0, 0.0])
    assert env.state[1] > CENTRE


def test_collision_off_road_and_truncation():
    env = scene(gap=0.5, v_lead=10.0, ego=(0.0, CENTRE, 0.0, 30.0))
    *_, terminated, _, info = env.step([0.0, 0.0])
    assert terminated and info["collision"]
    env = scene(ego=(0.0, 0.05, -0.5, 20.0))
    *_, terminated, _, info = env.step([0.0, 0.0])
    assert terminated and info["off_road"]
    env = scene(max_steps=3)
    assert [env.step([0.0, 0.0])[3] for _ in range(3)] == [False, False, True]


def test_vehicle_position_integrates_its_speed_profile():
    car = Vehicle(1, 10.0, 25.0, amp=2.0, period=12.0, phase=0.7)
    t = np.linspace(0, 30, 30001)
    numeric = 10.0 + np.concatenate([[0], np.cumsum((car.speed(t[1:]) + car.speed(t[:-1])) / 2 * np.diff(t))])
    assert np.allclose(car.position(t), numeric, atol=1e-6)


def test_random_traffic_is_seeded():
    a, b, c = HighwayEnv(), HighwayEnv(), HighwayEnv()
    assert np.array_equal(a.reset(seed=3)[0], b.reset(seed=3)[0])
    c.reset(seed=4)
    assert a.traffic == b.traffic and a.traffic != c.traffic
    assert 30 <= a.lead()[0] <= 60


@pytest.mark.parametrize("kwargs", [{"n_lanes": 0}, {"target_lane": 3}, {"max_steps": 0}])
def test_bad_env_arguments(kwargs):
    with pytest.raises(ValueError):
        HighwayEnv(**kwargs)


def test_bad_vehicles():
    with pytest.raises(ValueError, match="amp <= v0"):
        Vehicle(1, 0.0, 5.0, amp=6.0)
    with pytest.raises(ValueError, match="lane 5"):
        HighwayEnv().reset(options={"traffic": [Vehicle(5, 10.0, 20.0)]})


# --- the driving demonstrations ------------------------------------------------------------------


def test_drive_is_reproducible_and_well_formed():
    style = dd.BATCH_STYLES[3]
    a, b = dd.drive(style, seed=11, duration=5.0), dd.drive(style, seed=11, duration=5.0)
    assert a.equals(b) and list(a.columns) == list(dd.COLUMNS) and len(a) == 50
    assert np.allclose(np.diff(a["t"]), DT)
    assert not a.equals(dd.drive(style, seed=12, duration=5.0))


def test_save_refuses_to_overwrite_and_load_round_trips(tmp_path):
    meta, _ = dd.load()
    demos = [dd.drive(dd.BATCH_STYLES[1], seed=1, duration=2.0)]
    meta = meta.iloc[:1]
    dd.save(meta, demos, tmp_path)
    with pytest.raises(FileExistsError, match="--force"):
        dd.save(meta, demos, tmp_path)
    dd.save(meta, demos, tmp_path, force=True)
    meta2, demos2 = dd.load(tmp_path)
    assert meta2.equals(meta) and demos2[0].equals(demos[0])


def test_cli_refuses_to_overwrite(tmp_path):
    (tmp_path / "index.csv").write_text("keep me")
    with pytest.raises(SystemExit, match="--force"):
        dd.main(["--out", str(tmp_path)])
    assert (tmp_path / "index.csv").read_text() == "keep me"


def test_committed_demos_realise_the_papers_graphs():
    """The scripted drivers were designed so that each batch's graph at eps = 0.1 is the paper's
    (Fig. "DAGs for the CARLA simulator experiment"): this pins that design on the committed demos,
    and the robustness signs that produce it (phi3 = -1 in all of batch 3, phi2 < 0 in all of batch 2)."""
    meta, demos = dd.load()
    assert len(demos) == 15 and (meta["batch"].value_counts() == 5).all()
    assert all(27.0 <= len(d) * DT <= 33.0 for d in demos)
    Z = dd.scores(demos)
    edges = {b: {(u, v) for u, v, _ in learn_graph(Z[meta["batch"].to_numpy() == b], eps=0.1).edges()}
             for b in (1, 2, 3)}
    assert edges == {b: set(e) for b, e in dd.PAPER_EDGES.items()}  # the reason: the paper's figure
    raw = dd.scores(demos, normalised=False)
    assert raw.loc[meta["batch"].to_numpy() == 3, "phi3"].eq(-1).all()
    assert (raw.loc[meta["batch"].to_numpy() == 2, "phi2"] < 0).all()
    assert dd.SPECS[1].formula == f"always(speed >= 0 and speed <= {SPEED_LIMIT:.4f})"
    assert SAFE_DISTANCE == 15.0 and SPEED_LIMIT == pytest.approx(29.0576)
