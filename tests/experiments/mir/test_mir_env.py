"""Tests for peg_utils.experiments.mir.env: kinematics, lidar, collision/goal, episode ends, seeding, check_env."""

import math
import os
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

from peg_utils.experiments.mir import bench as bench_mir
from peg_utils.experiments.mir import env as mir_nav
from peg_utils.experiments.mir.env import MirNavEnv

AWAY = [(-2.0, 0.0, 0.0), (0.0, 0.0, 0.0), (2.0, 0.0, 0.0)]  # cubes on y = 0, clear of the y < -2 lane
LANE = dict(goal=(1.5, 3.0), obstacles=AWAY)


@pytest.fixture
def env():
    e = MirNavEnv()
    yield e
    e.close()


@pytest.fixture(scope="module")
def shared():
    e = MirNavEnv()
    yield e
    e.close()


def run(env, action, n):
    """The n step() results under a constant action."""
    return [env.step(np.asarray(action, dtype=np.float32)) for _ in range(n)]


def ramp_distance(t, v, a):
    """Distance covered from rest after t seconds under command v with acceleration limit a."""
    t_reach = abs(v) / a
    return math.copysign(a * t**2 / 2, v) if t <= t_reach else v * t_reach / 2 + v * (t - t_reach)


def rotate(u, v, yaw):
    return u * math.cos(yaw) - v * math.sin(yaw), u * math.sin(yaw) + v * math.cos(yaw)


# --- analytic references --------------------------------------------------------------------------


def ray_box(ox, oy, dx, dy, cx, cy, hx, hy, yaw):
    """(entry distance, chord length) of the ray o + t d (|d| = 1) through a box; a miss has chord < 0."""
    u, v = rotate(ox - cx, oy - cy, -yaw)
    du, dv = rotate(dx, dy, -yaw)
    lo, hi = 0.0, math.inf
    for p, d, h in ((u, du, hx), (v, dv, hy)):
        if abs(d) < 1e-15:
            lo, hi = (lo, hi) if abs(p) <= h else (math.inf, -math.inf)
            continue
        t1, t2 = sorted(((-h - p) / d, (h - p) / d))
        lo, hi = max(lo, t1), min(hi, t2)
    return lo, hi - lo


def wall_boxes():
    (hx, hy), t = mir_nav.ROOM_HALF, mir_nav.WALL_THICKNESS / 2
    return [(hx, 0, t, hy + t, 0), (-hx, 0, t, hy + t, 0), (0, hy, hx + t, t, 0), (0, -hy, hx + t, t, 0)]


def analytic_lidar(pose, obstacles):
    """Exact 2-D ranges of the 16 beams, and a mask of the beams passing within 0.1 mm of a box edge
    (PyBullet's ray-triangle test has a ~0.05 mm tolerance at edges: such grazes may hit or miss)."""
    origin, angle = mir_nav.lidar_geometry()
    x, y, yaw = pose
    boxes = wall_boxes() + [(cx, cy, 0.25, 0.25, cyaw) for cx, cy, cyaw in obstacles]
    corners = [np.add((cx, cy), rotate(sx * hx, sy * hy, byaw))
               for cx, cy, hx, hy, byaw in boxes for sx in (-1, 1) for sy in (-1, 1)]
    ranges, grazing = [], []
    for (u, v), a in zip(origin, angle, strict=True):
        ox, oy = np.add((x, y), rotate(u, v, yaw))
        dx, dy = math.cos(a + yaw), math.sin(a + yaw)
        ranges.append(min(lo for lo, chord in (ray_box(ox, oy, dx, dy, *b) for b in boxes) if chord >= 0))
        grazing.append(any(0 < (px - ox) * dx + (py - oy) * dy <= ranges[-1] + 0.01
                           and abs((px - ox) * dy - (py - oy) * dx) < 1e-4 for px, py in corners))
    return np.clip(ranges, mir_nav.LIDAR_MIN, mir_nav.LIDAR_MAX), np.array(grazing)


def rect(cx, cy, hx, hy, yaw):
    return [np.add((cx, cy), rotate(u, v, yaw)) for u, v in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))]


def sat_gap(a, b):
    """Largest separating-axis gap of two convex polygons: > 0 apart, < 0 overlapping."""
    gap = -math.inf
    for poly in (a, b):
        for i in range(len(poly)):
            edge = poly[(i + 1) % len(poly)] - poly[i]
            n = np.array([-edge[1], edge[0]]) / np.hypot(*edge)
            pa, pb = [p @ n for p in a], [p @ n for p in b]
            gap = max(gap, min(pb) - max(pa), min(pa) - max(pb))
    return gap


# --- kinematics -----------------------------------------------------------------------------------


@pytest.mark.parametrize("yaw", [0.0, 2.0, -2.5])
def test_straight_line_follows_the_acceleration_ramp(env, yaw):
    x0, y0 = -0.5, -2.6
    env.reset(seed=0, options=dict(start_pose=(x0, y0, yaw), **LANE))
    steps = run(env, (1.0, 0.0), 10)
    np.testing.assert_allclose([s[0][2] for s in steps[:4]], [0.2, 0.4, 0.5, 0.5], atol=1e-6)  # 2 m/s^2
    d = ramp_distance(1.0, 0.5, 2.0)  # 0.4375 m after 1 s
    np.testing.assert_allclose(env.pose, (x0 + d * math.cos(yaw), y0 + d * math.sin(yaw), yaw), atol=1e-12)
    assert steps[-1][4]["x"] == env.pose[0] and not any(s[2] or s[3] for s in steps)


def test_turn_in_place_and_reverse(env):
    env.reset(seed=0, options=dict(start_pose=(0.0, -2.6, 0.3), **LANE))
    steps = run(env, (0.0, 1.0), 10)
    np.testing.assert_allclose([s[0][3] for s in steps[:4]], [0.25, 0.5, 0.7, 0.7], atol=1e-6)  # 2.5 rad/s^2
    np.testing.assert_allclose(env.pose, (0.0, -2.6, 0.3 + ramp_distance(1.0, 0.7, 2.5)), atol=1e-12)
    env.reset(seed=0, options=dict(start_pose=(0.0, -2.6, 0.0), **LANE))
    steps = run(env, (-1.0, 0.0), 10)
    assert steps[-1][0][2] == pytest.approx(-0.5)
    np.testing.assert_allclose(env.pose, (-ramp_distance(1.0, 0.5, 2.0), -2.6, 0.0), atol=1e-12)


def test_constant_command_drives_a_circle_of_radius_v_over_w(env):
    env.reset(seed=0, options=dict(start_pose=(-1.0, -2.6, 0.0), **LANE))
    run(env, (1.0, 1.0), 3)  # both ramps are over by t = 0.28 s
    pts = []
    for _ in range(25):
        env.step(np.ones(2, np.float32))
        pts.append(env.pose[:2])
    pts = np.array(pts)
    a, b, c = pts[0], pts[len(pts) // 2], pts[-1]
    # circumcentre of three points on the path
    d = 2 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
    ux = ((a @ a) * (b[1] - c[1]) + (b @ b) * (c[1] - a[1]) + (c @ c) * (a[1] - b[1])) / d
    uy = ((a @ a) * (c[0] - b[0]) + (b @ b) * (a[0] - c[0]) + (c @ c) * (b[0] - a[0])) / d
    np.testing.assert_allclose(np.hypot(*(pts - (ux, uy)).T), 0.5 / 0.7, atol=1e-9)


def test_speed_limits_clip_commands_and_actions_are_clipped():
    env = MirNavEnv(action_scale=(2.0, 3.0))
    try:
        env.reset(seed=0, options=dict(start_pose=(-2.0, -2.6, 0.0), **LANE))
        obs = [s[0] for s in run(env, (1.0, 0.0), 8)]
        np.testing.assert_allclose([o[2] for o in obs], [0.2, 0.4, 0.6, 0.8, 1.0, 1.0, 1.0, 1.0], atol=1e-6)
        env.reset(seed=0, options=dict(start_pose=(0.0, -2.6, 0.0), **LANE))
        assert run(env, (0.0, -1.0), 8)[-1][0][3] == pytest.approx(-1.5)
    finally:
        env.close()
    default = MirNavEnv()
    try:
        default.reset(seed=0, options=dict(start_pose=(0.0, -2.6, 0.0), **LANE))
        last = run(default, (7.0, -3.0), 5)[-1][0]
        assert last[2] == pytest.approx(0.5) and last[3] == pytest.approx(-0.7)
    finally:
        default.close()


# --- lidar ----------------------------------------------------------------------------------------


def test_lidar_geometry_matches_the_mir_scanners():
    origin, angle = mir_nav.lidar_geometry()
    assert (origin[:8] == (0.4288, 0.2358)).all() and (origin[8:] == (-0.3548, -0.2352)).all()
    # beam 0 = front beam 30: 45 - 135 + 15 deg; beam 15 = back beam 520: -135 - 135 + 260 deg
    assert math.degrees(angle[0]) == pytest.approx(-75.0) and math.degrees(angle[15]) == pytest.approx(-10.0)
    assert math.degrees(angle[2]) == pytest.approx(-7.5)  # kept index 135 -> front beam 165
    assert math.degrees(angle[8]) == pytest.approx(114.0)  # kept index 539 -> back beam 48


def test_lidar_to_a_wall_and_a_cube_in_front(env):
    yaw = math.radians(7.5)  # beam 2 (-7.5 deg in the robot frame) points along +x
    sx, sy = np.add((0.0, -2.6), rotate(0.4288, 0.2358, yaw))
    obs, _ = env.reset(seed=0, options=dict(start_pose=(0.0, -2.6, yaw), **LANE))
    assert obs[4 + 2] == pytest.approx(2.85 - sx, abs=1e-5)
    cubes = [(sx + 1.0 + 0.25, sy, 0.0), (-2.0, 0.0, 0.0), (2.0, 0.0, 0.0)]
    obs, _ = env.reset(seed=0, options=dict(start_pose=(0.0, -2.6, yaw), goal=(1.5, 3.0), obstacles=cubes))
    assert obs[4 + 2] == pytest.approx(1.0, abs=1e-5)


@pytest.mark.parametrize("seed", range(6))
def test_lidar_matches_analytic_ray_casting_on_random_layouts(env, seed):
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(60):
        obs, _, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        ref, grazing = analytic_lidar((info["x"], info["y"], info["yaw"]), info["obstacles"])
        np.testing.assert_allclose(obs[4:][~grazing], ref[~grazing], atol=1e-5)
        if terminated or truncated:
            break


# --- collision and goal ---------------------------------------------------------------------------


def test_point_distances_to_walls_and_cubes():
    assert mir_nav.wall_distance(0.0, 0.0) == pytest.approx(2.85)
    assert mir_nav.wall_distance(2.5, -3.8) == pytest.approx(0.05)
    assert mir_nav.cube_distance(1.0, 2.0, 1.0, 2.0, 0.3) == pytest.approx(-0.25)  # centre: inside
    assert mir_nav.cube_distance(1.6, 2.0, 1.0, 2.0, 0.0) == pytest.approx(0.35)  # off a face
    assert mir_nav.cube_distance(1.35, 2.35, 1.0, 2.0, 0.0) == pytest.approx(math.hypot(0.1, 0.1))  # off a corner
    u, v = rotate(0.35, 0.35, 0.7)  # the same corner point with the cube turned by 0.7 rad
    assert mir_nav.cube_distance(1.0 + u, 2.0 + v, 1.0, 2.0, 0.7) == pytest.approx(math.hypot(0.1, 0.1))


@pytest.mark.parametrize("seed", [1, 2])
def test_safety_clearance_is_negative_exactly_when_the_env_reports_a_collision(env, seed):
    """2000 random poses per layout, many near a wall or a cube: the sign of the clearance (phi_s's
    signal) and robo-gym's three collision tests agree everywhere."""
    _, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    hx, hy = mir_nav.INNER_HALF
    near = info["obstacles"][rng.integers(0, 3, 1000), :2] + rng.uniform(-0.9, 0.9, (1000, 2))
    poses = np.vstack([np.column_stack([rng.uniform(-hx, hx, 1000), rng.uniform(-hy, hy, 1000)]), near])
    poses = np.clip(poses, -np.array(mir_nav.INNER_HALF) + 0.01, np.array(mir_nav.INNER_HALF) - 0.01)
    collided = clear = 0
    for (x, y), yaw in zip(poses, rng.uniform(-np.pi, np.pi, len(poses)), strict=True):
        env.reset(options={"start_pose": (x, y, yaw), "goal": info["goal"], "obstacles": info["obstacles"]})
        clearance = mir_nav.safety_clearance(x, y, yaw, info["obstacles"])
        assert (clearance < 0) == env.collided(), (x, y, yaw, clearance)
        collided += clearance < 0
        clear += clearance > 0.05
    assert collided > 300 and clear > 300  # both sides are well sampled


def test_driving_into_a_wall_terminates_with_the_collision_reward(env):
    env.reset(seed=0, options=dict(start_pose=(1.8, -2.6, 0.0), **LANE))
    for _ in range(40):
        obs, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0], np.float32))
        if terminated:
            break
    assert terminated and not truncated and reward == -200.0
    assert info["collision"] and not info["is_success"] and info["final_status"] == "collision"
    front_scanner_x = info["x"] + 0.4288
    assert 2.85 - front_scanner_x < mir_nav.COLLISION_RANGE <= 2.85 - (front_scanner_x - 0.05)


def corner_pose(target, yaw=0.5, gap=0.0):
    """Robot pose whose rear-left corner (its lowest-x point at this yaw) sits gap to the +x of target."""
    cx, cy = rotate(-0.45, 0.29, yaw)
    return (target[0] + gap - cx, target[1] - cy, yaw)


@pytest.mark.parametrize("gap, expected", [(-0.005, True), (0.005, False)])
def test_corner_contact_with_a_wall_is_a_collision(env, gap, expected):
    pose = corner_pose((-2.85, 0.0), gap=gap)
    cubes = [(0.0, 2.0, 0.0), (1.5, 2.0, 0.0), (-1.0, 2.5, 0.0)]
    env.reset(seed=0, options=dict(start_pose=pose, goal=(1.5, 3.0), obstacles=cubes))
    scanners = [np.add(pose[:2], rotate(u, v, pose[2])) for u, v in ((0.4288, 0.2358), (-0.3548, -0.2352))]
    assert min(mir_nav.wall_distance(*s) for s in scanners) > 0.3  # only the contact test can fire
    assert env.in_contact() is expected
    _, reward, terminated, _, info = env.step(np.zeros(2, np.float32))
    assert terminated is expected and info["collision"] is expected and (reward == -200.0) is expected


@pytest.mark.parametrize("gap, expected", [(mir_nav.SAFETY_RADIUS - 0.25 - 0.01, True),
                                           (mir_nav.SAFETY_RADIUS - 0.25 + 0.01, False)])
def test_corner_within_the_safety_radius_of_a_cube_is_a_collision(env, gap, expected):
    cube = (0.0, -1.0, 0.0)
    pose = corner_pose((cube[0] + 0.25, cube[1]), gap=gap)
    env.reset(seed=0, options=dict(start_pose=pose, goal=(1.5, 3.0), obstacles=[cube, (-2, 2, 0), (2, 2, 0)]))
    assert not env.in_contact()
    assert env.collided() is expected


def test_a_short_beam_is_a_collision_before_contact(env):
    yaw = math.radians(7.5)
    sx, sy = np.add((0.0, -2.6), rotate(0.4288, 0.2358, yaw))
    cubes = [(sx + 0.12 + 0.25, sy, 0.0), (-2.0, 0.0, 0.0), (2.0, 0.0, 0.0)]
    env.reset(seed=0, options=dict(start_pose=(0.0, -2.6, yaw), goal=(1.5, 3.0), obstacles=cubes))
    obs, reward, terminated, _, info = env.step(np.zeros(2, np.float32))
    assert obs[4 + 2] == pytest.approx(0.12, abs=1e-5) and not env.in_contact()
    assert terminated and info["collision"] and reward == -200.0


@settings(deadline=None, max_examples=150)
@given(st.floats(-1.6, 1.6), st.floats(-1.4, 1.4), st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi))
def test_contact_agrees_with_separating_axes(shared, x, y, yaw, cube_yaw):
    env = shared
    cube = (0.0, 0.0, cube_yaw)
    env.reset(seed=0, options=dict(start_pose=(x, y, yaw), goal=(1.5, 3.0),
                                   obstacles=[cube, (-2.5, 3.0, 0.0), (2.5, 3.0, 0.0)]))
    gap = sat_gap(rect(x, y, 0.45, 0.29, yaw), rect(*cube[:2], 0.25, 0.25, cube_yaw))
    # PyBullet's box-box distance is exact to a fraction of a millimetre, not to 1e-6: a 0.1 mm
    # overlap at a corner can read as touching-but-not-penetrating. Compare beyond 0.5 mm.
    if abs(gap) > 5e-4:
        assert env.in_contact() == bool(gap < 0)


@settings(deadline=None, max_examples=100)
@given(st.floats(-2.9, 2.9), st.floats(-3.9, 3.9), st.floats(-math.pi, math.pi))
def test_wall_contact_agrees_with_separating_axes(shared, x, y, yaw):
    env = shared
    # cubes parked outside the room so only walls matter
    env.reset(seed=0, options=dict(start_pose=(np.clip(x, -2.84, 2.84), np.clip(y, -3.84, 3.84), yaw),
                                   goal=(1.5, 3.0), obstacles=[(10.0, 10.0, 0.0)] * 3))
    x, y, yaw = env.pose
    robot = rect(x, y, 0.45, 0.29, yaw)
    gaps = [sat_gap(robot, rect(*box)) for box in wall_boxes()]
    if min(abs(g) for g in gaps) > 1e-6:
        assert env.in_contact() == bool(min(gaps) < 0)


def test_reaching_the_goal_terminates_with_the_goal_reward(env):
    env.reset(seed=0, options=dict(start_pose=(0.0, -2.6, math.pi / 2), goal=(0.0, -1.6),
                                   obstacles=[(-2.0, 0.0, 0.0), (0.0, 1.5, 0.0), (2.0, 0.0, 0.0)]))
    prev, rewards = 1.0, []
    for _ in range(40):
        obs, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0], np.float32))
        rewards.append((reward, prev - obs[0]))
        prev = obs[0]
        if terminated:
            break
    assert terminated and not truncated and reward == 100.0 and obs[0] < 0.2 <= rewards[-1][1] + obs[0]
    assert info["is_success"] and not info["collision"] and info["final_status"] == "success"
    assert rewards[0][0] == pytest.approx(-0.30)  # no progress term on the first step (robo-gym)
    for r, progress in rewards[1:-1]:
        assert r == pytest.approx(50 * progress - 0.30, abs=1e-4)


# --- episode ends and seeding ---------------------------------------------------------------------


def test_truncation_at_500_steps_is_not_termination(env):
    env.reset(seed=4)
    for t in range(1, 501):
        _, _, terminated, truncated, info = env.step(np.zeros(2, np.float32))
        assert not terminated and truncated is (t == 500) and info["t"] == t
    assert info["final_status"] == "max_steps_exceeded" and not info["collision"] and not info["is_success"]


def test_short_horizon_and_termination_before_truncation():
    env = MirNavEnv(max_steps=3)
    try:
        env.reset(seed=0, options=dict(start_pose=(1.5, -2.6, 0.0), **LANE))
        ends = [s[2:4] for s in run(env, (1.0, 0.0), 3)]
        assert ends[:2] == [(False, False), (False, False)] and ends[2] == (False, True)
        env.reset(seed=0, options=dict(start_pose=corner_pose((-2.85, 0.0), gap=-0.01), goal=(1.5, 3.0),
                                       obstacles=AWAY))
        assert run(env, (0.0, 0.0), 1)[0][2:4] == (True, False)
    finally:
        env.close()


def test_same_seed_same_layout_and_observations():
    a, b = MirNavEnv(), MirNavEnv()
    try:
        acts = np.random.default_rng(1).uniform(-1, 1, (80, 2)).astype(np.float32)
        oa, ia = a.reset(seed=11)
        ob, ib = b.reset(seed=11)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ia["obstacles"], ib["obstacles"])
        np.testing.assert_array_equal(ia["goal"], ib["goal"])
        for act in acts:
            sa, sb = a.step(act), b.step(act)
            np.testing.assert_array_equal(sa[0], sb[0])
            assert sa[1:4] == sb[1:4]
            if sa[2] or sa[3]:
                break
        # later unseeded resets continue the seeded stream identically
        a.reset(seed=11)
        b.reset(seed=11)
        np.testing.assert_array_equal(a.reset()[0], b.reset()[0])
        assert not np.array_equal(a.reset(seed=12)[1]["obstacles"], ia["obstacles"])
    finally:
        a.close()
        b.close()


def test_a_pickled_env_goes_on_exactly_as_the_original():
    import pickle

    a = MirNavEnv()
    acts = np.random.default_rng(2).uniform(-1, 1, (300, 2)).astype(np.float32)
    a.reset(seed=21)
    for act in acts[:20]:
        a.step(act)
    b = pickle.loads(pickle.dumps(a))   # mid-episode: the pose, the cubes and the generator travel
    try:
        assert b._client != a._client    # its own PyBullet world
        steps = 0
        for act in acts[20:]:
            sa, sb = a.step(act), b.step(act)
            np.testing.assert_array_equal(sa[0], sb[0])
            assert sa[1:4] == sb[1:4] and sa[4]["final_status"] == sb[4]["final_status"]
            steps += 1
            if sa[2] or sa[3]:
                np.testing.assert_array_equal(a.reset()[0], b.reset()[0])  # the seeded stream goes on too
        assert steps == 280
    finally:
        a.close()
        b.close()


def test_random_layouts_follow_robo_gym_ranges(env):
    bands = set()
    for seed in range(200):
        _, info = env.reset(seed=seed)
        x, y, yaw, (gx, gy), cubes = info["x"], info["y"], info["yaw"], info["goal"], info["obstacles"]
        assert -2 <= x <= 2 and 2.1 <= abs(y) <= 3.1 and -math.pi <= yaw < math.pi
        assert -2 <= gx <= 2 and 2.1 <= abs(gy) <= 3.1 and np.sign(gy) == -np.sign(y)
        for (cx, cy, cyaw), (lo, hi) in zip(cubes, mir_nav.OBSTACLE_X, strict=True):
            assert lo <= cx <= hi and -1 <= cy <= 1 and -math.pi <= cyaw <= math.pi
        assert not env.collided()  # spawns never collide
        bands.add(np.sign(y))
    assert bands == {-1.0, 1.0}


# --- gymnasium contract and inputs ----------------------------------------------------------------


def test_check_env_passes_without_warnings(env):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # render check skipped: the env has no render modes (metadata["render_modes"] == [])
        check_env(env, skip_render_check=True)


def test_observations_stay_in_the_observation_space(env):
    rng = np.random.default_rng(0)
    env.action_space.seed(0)
    obs, info = env.reset(seed=0)
    assert set(info) == {"x", "y", "yaw", "goal", "obstacles", "t", "collision", "is_success", "final_status"}
    for _ in range(3000):
        assert env.observation_space.contains(obs), obs
        obs, _, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            obs, info = env.reset(seed=int(rng.integers(1000)))
    assert obs.dtype == np.float32 and obs.shape == (20,)


def test_bad_inputs_raise_value_error(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="start_pose"):
        env.reset(options={"start_pose": (0.0, 5.0, 0.0)})
    with pytest.raises(ValueError, match="obstacles"):
        env.reset(options={"obstacles": [(0.0, 0.0, 0.0)]})
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"target": (0.0, 0.0)})
    with pytest.raises(ValueError, match="max_steps"):
        MirNavEnv(max_steps=0)
    with pytest.raises(ValueError, match="action_scale"):
        MirNavEnv(action_scale=(0.5, -1.0))


def test_bench_measure_reports_rates():
    run_ = bench_mir.measure(steps=300, seed=0)
    assert run_["steps"] == 300
    assert run_["steps_per_s"] == pytest.approx(300 / run_["wall_s"])
    assert run_["cpu_steps_per_s"] == pytest.approx(300 / run_["cpu_s"])
    assert run_["episodes"] == bench_mir.measure(steps=300, seed=0)["episodes"]  # seeded: same episodes
    with pytest.raises(ValueError, match="steps"):
        bench_mir.measure(steps=0)


def test_bench_measure_best_keeps_the_fastest_repeat_and_every_repeat():
    best = bench_mir.measure_best(steps=200, repeats=3)
    rates = [rep["steps_per_s"] for rep in best["repeats"]]
    assert len(rates) == 3 and best["steps_per_s"] == max(rates)
    seeded = [bench_mir.measure(200, seed=k)["episodes"] for k in range(3)]
    assert [rep["episodes"] for rep in best["repeats"]] == seeded
    assert 0 <= best["cores_busy_elsewhere"] <= os.cpu_count()
    with pytest.raises(ValueError, match="repeats"):
        bench_mir.measure_best(steps=200, repeats=0)


def test_cores_busy_elsewhere_sees_a_process_spinning_beside_it():
    """The check behind "timed with nothing else running": a child process spinning one core for the whole
    window reads as at least half a core busy, whatever else the machine runs (a check that saw nothing would
    read 0 on an idle machine and fail here)."""
    import subprocess
    import sys
    import time

    spin = subprocess.Popen([sys.executable, "-c", "import time\nt = time.time()\nwhile time.time() - t < 20: pass"])
    try:
        time.sleep(0.5)  # the child is up and spinning
        assert bench_mir.cores_busy_elsewhere(1.0) >= 0.5
    finally:
        spin.kill()
        spin.wait()


def test_bench_main_prints_and_returns_the_rate(capsys):
    rate = bench_mir.main(["--steps", "200", "--repeats", "1"])
    out = capsys.readouterr().out
    assert f"MirNavEnv: {rate:,.0f} env steps/s on one core" in out and "repeat 1: 200 steps" in out


def test_td3_update_cost_times_gradient_steps_and_the_ceiling_is_transitions_per_step_over_their_cost():
    row = bench_mir._update_ms((16, 8, 5), fill_steps=150)
    assert (row["batch_size"], row["width"]) == (16, 8) and row["ms_per_update"] > 0
    assert bench_mir.td3_ceiling(10.0, transitions_per_update=5) == pytest.approx(500.0)
    assert bench_mir.td3_ceiling(10.0) == pytest.approx(500.0)  # one gradient step per step of TD3_ENVS = 5 envs
