"""MiR100 navigation with obstacles in PyBullet: a replica of robo-gym's ObstacleAvoidanceMir100 (Sec. 4.2).

The paper's environment is robo-gym's Gazebo MiR100 (App. "MiR100 Navigation Experiment"). This module rebuilds its
task with a kinematic robot in a PyBullet ``DIRECT`` client (one per env, no ``stepSimulation``). Facts taken from
the robo-gym, robo-gym-robot-servers and mir_robot sources:

- Room (``lab_6x8.world``): four walls 0.15 m thick and 0.5 m high, centred on x = +-2.925 (8 m long) and y =
  +-3.925 (6 m long), so the free interior is 5.7 m x 7.7 m. (The world file shifts the whole room by (-0.027,
  0.014) m; we keep it centred on the origin.)
- Robot: a 0.9 m x 0.58 m box (``mir100_utils``), 0.352 m high, whose pose (x, y, yaw) is its centre. Differential
  drive at 10 Hz; the MiR diff-drive controller limits speeds to 1.0 m/s and 1.5 rad/s and accelerations to 2.0
  m/s^2 and 2.5 rad/s^2. The action in [-1, 1]^2 is scaled by (0.5 m/s, 0.7 rad/s) into the (linear, angular)
  velocity command, held for the whole step.
- Lidar: two SICK S300 scanners (541 beams over 270 deg, 0.05-29 m) at (0.4288, 0.2358) yawed +45 deg and at
  (-0.3548, -0.2352) yawed -135 deg, 0.1914 m above the floor. The robot server keeps front beams 30..530 and back
  beams 10..520 (1012 beams, front first); the env keeps the 16 beams at ``round(linspace(0, 1011, 16))`` of that
  list (``downsample_list_to_len``), clipped to [0.05, 29] m.
- Observation (20-D, float32): ``[p, theta, v, w, lidar_1..lidar_16]``: goal distance (m) and bearing in the robot
  frame (rad, in [-pi, pi)), the measured linear (m/s) and angular (rad/s) velocity after the step, and the 16
  ranges (m).
- Layout from the env's seed (robo-gym's order of draws): robot x ~ U[-2, 2], y ~ U[-3.1, -2.1] or U[2.1, 3.1] (fair
  coin), yaw ~ U[-pi, pi]; goal x ~ U[-2, 2], y in the opposite band; three 0.5 m cubes at x ~ U[-2.4, -1.5],
  U[-0.5, 0.5], U[1.5, 2.4], y ~ U[-1, 1], yaw ~ U[-pi, pi]. (robo-gym draws the coin from numpy's global generator;
  here everything comes from ``self.np_random``. Its minimum start-goal distance of 1 m always holds for opposite
  bands, 4.2 m apart.)
- Reward: ``50 * (d_prev - d) - (0.30 |a_lin| + 0.03 |a_ang|)`` with d the robot-goal distance and a the unscaled
  action; the progress term is 0 on an episode's first step (robo-gym has no previous distance then). Collision sets
  the reward to -200 and terminates; the goal (d < 0.2 m) sets it to +100 and terminates (goal checked last, so it
  wins a tie); 500 steps truncate (not terminate).
- Collision, robo-gym's three tests: (i) robot contact with a wall or cube: ``getClosestPoints`` at distance 0 (only
  for bodies within reach of the robot's circumscribed circle, which changes nothing); (ii) a scanner beam below
  0.15 m: robo-gym takes the minimum over all 1012 beams, which we compute exactly up to the 0.5 deg beam spacing as
  the distance from each scanner to the nearest wall or cube face (the unscanned sector behind each scanner lies
  inside the robot box, except a sliver at most 1.8 cm in front of the front face); it implies "any of the 16
  observed ranges < 0.15 m"; (iii) a robot corner within 0.40 m of a cube's centre
  (``_robot_close_to_sim_obstacle``).
- Pose update: each velocity ramps towards its command at the acceleration limit, so the step's travelled distance
  and heading change are the exact integrals of the ramp; the robot then moves along the circular arc with that
  length and turn (exact for constant velocities). Velocities are noise-free (Gazebo's odometry and scanners add
  small noise).
- PyBullet: every body is static (mass 0) and only queried. The scanner rays are cast against triangle-mesh copies
  of the walls and cubes (ranges match exact 2-D ray casting to 1e-5 m, except beams within ~0.05 mm of a box edge,
  which may hit or miss it), and the contact test uses box shapes, exact at distance 0 (``MirNavEnv._body``).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pybullet as pb

from peg_utils.experiments.shared import wrap_angle

DT = 0.1                                  # s, 10 Hz
ROOM_HALF = (2.925, 3.925)                # m, wall centre lines
WALL_THICKNESS, WALL_HEIGHT = 0.15, 0.5   # m
INNER_HALF = (ROOM_HALF[0] - WALL_THICKNESS / 2, ROOM_HALF[1] - WALL_THICKNESS / 2)  # 2.85, 3.85
ROBOT_SIZE = (0.9, 0.58, 0.352)           # m, length, width, height
MAX_VEL = (1.0, 1.5)                      # m/s, rad/s (diff-drive controller)
MAX_ACC = (2.0, 2.5)                      # m/s^2, rad/s^2
ACTION_SCALE = (0.5, 0.7)                 # m/s, rad/s per unit action
VEL_TOLERANCE = 0.1                       # observation-space margin on the velocity limits (robo-gym)
CUBE_SIZE = 0.5                           # m
N_OBSTACLES = 3
LIDAR_MIN, LIDAR_MAX = 0.05, 29.0         # m
LIDAR_HEIGHT = 0.1914                     # m
N_RAYS = 16
COLLISION_RANGE = 0.15                    # m, minimum scanner range
SAFETY_RADIUS = 0.40                      # m, robot corner to cube centre
GOAL_DISTANCE = 0.2                       # m
MAX_STEPS = 500
GOAL_REWARD, COLLISION_REWARD = 100.0, -200.0
PROGRESS_GAIN, POWER_COST = 50.0, (0.30, 0.03)
START_BAND = (2.1, 3.1)                   # m, |y| of the robot's and the goal's spawn bands
OBSTACLE_X = ((-2.4, -1.5), (-0.5, 0.5), (1.5, 2.4))
P_MAX = math.hypot(2 * INNER_HALF[0], 2 * INNER_HALF[1])  # m, the longest distance inside the room

# (x, y, yaw, first kept beam, kept beams) of the front and back scanners in the robot frame.
SCANNERS = ((0.4288, 0.2358, math.pi / 4, 30, 501), (-0.3548, -0.2352, -3 * math.pi / 4, 10, 511))
_SCANNER_XY = tuple(scanner[:2] for scanner in SCANNERS)
BEAMS_PER_SCAN, SCAN_FOV = 541, 1.5 * math.pi
_HALF_DIAG = math.hypot(ROBOT_SIZE[0], ROBOT_SIZE[1]) / 2
_CUBE_HALF_DIAG = CUBE_SIZE / math.sqrt(2)
_RAY_GROUP, _ROBOT_GROUP, _SOLID_GROUP = 1, 2, 4  # PyBullet collision filter groups
# 12 triangles of a box whose 8 corners are numbered 4 * (x > 0) + 2 * (y > 0) + (z > 0)
_BOX_TRIANGLES = (0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5, 0, 4, 5, 0, 5, 1,
                  2, 3, 7, 2, 7, 6, 0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3)
_REACH = _HALF_DIAG + max(_CUBE_HALF_DIAG + COLLISION_RANGE, SAFETY_RADIUS)  # cube centre, robot centre


def lidar_geometry() -> tuple[np.ndarray, np.ndarray]:
    """Origins (16, 2) and directions (16,) in the robot frame of the 16 observed beams (module doc)."""
    kept = np.concatenate([np.stack([np.full(n, k), first + np.arange(n)], 1)
                           for k, (_, _, _, first, n) in enumerate(SCANNERS)])
    picked = kept[np.round(np.linspace(0, len(kept) - 1, N_RAYS)).astype(int)]
    scanner = np.array(SCANNERS)[picked[:, 0]]
    beam_angle = -SCAN_FOV / 2 + picked[:, 1] * SCAN_FOV / (BEAMS_PER_SCAN - 1)
    return scanner[:, :2].copy(), wrap_angle(scanner[:, 2] + beam_angle)


def ramp(v0: float, command: float, max_acc: float, dt: float = DT) -> tuple[float, float]:
    """(velocity after dt, its integral over dt) when v0 moves towards ``command`` at <= max_acc."""
    dv = command - v0
    t_reach = abs(dv) / max_acc
    if t_reach >= dt:
        v1 = v0 + math.copysign(max_acc * dt, dv)
        return v1, 0.5 * (v0 + v1) * dt
    return command, 0.5 * (v0 + command) * t_reach + command * (dt - t_reach)


def to_room(x: float, y: float, yaw: float, local) -> list[tuple[float, float]]:
    """Points (u, v) of a body frame at (x, y) turned by yaw, in the room frame."""
    c, s = math.cos(yaw), math.sin(yaw)
    return [(x + c * u - s * v, y + s * u + c * v) for u, v in local]


def box_corners(x: float, y: float, yaw: float) -> list[tuple[float, float]]:
    """World corners of the robot box centred at (x, y) with heading yaw (``mir100_utils`` order)."""
    dx, dy = ROBOT_SIZE[0] / 2, ROBOT_SIZE[1] / 2
    return to_room(x, y, yaw, ((dx, -dy), (dx, dy), (-dx, dy), (-dx, -dy)))


def wall_distance(px: float, py: float) -> float:
    """Distance from a point inside the room to the nearest wall face (negative outside the interior)."""
    return min(INNER_HALF[0] - abs(px), INNER_HALF[1] - abs(py))


def _rectangle_distance(px, py, cx, cy, yaw, half_x, half_y) -> float:
    """Signed distance from a point to a rectangle centred at (cx, cy) turned by yaw (negative inside)."""
    c, s = math.cos(yaw), math.sin(yaw)
    u = abs((px - cx) * c + (py - cy) * s) - half_x
    v = abs((py - cy) * c - (px - cx) * s) - half_y
    return math.hypot(max(u, 0.0), max(v, 0.0)) + min(max(u, v), 0.0)


def cube_distance(px: float, py: float, cx: float, cy: float, yaw: float) -> float:
    """Signed distance from a point to the footprint of a cube centred at (cx, cy) turned by yaw."""
    return _rectangle_distance(px, py, cx, cy, yaw, CUBE_SIZE / 2, CUBE_SIZE / 2)


def cube_corners(x: float, y: float, yaw: float) -> np.ndarray:
    """(4, 2) footprint corners of a cube centred at (x, y) turned by yaw."""
    h = CUBE_SIZE / 2
    return np.array(to_room(x, y, yaw, ((h, h), (-h, h), (-h, -h), (h, -h))))


def safety_clearance(x: float, y: float, yaw: float, obstacles) -> float:
    """Margin (m) of the robot at (x, y, yaw) to robo-gym's collision tests (module doc); < 0 iff ``collided()``:
    the minimum of (ii) the scanners' range to the nearest surface (all 1012 beams) minus COLLISION_RANGE, (iii) a
    corner's distance to a cube centre minus SAFETY_RADIUS, (i) the footprint's gap to the walls and cubes.
    ``obstacles`` is (3, 3): cube x, y, yaw."""
    scanners, corners = to_room(x, y, yaw, _SCANNER_XY), box_corners(x, y, yaw)
    margins = [min(wall_distance(px, py) for px, py in scanners) - COLLISION_RANGE,
               min(wall_distance(px, py) for px, py in corners)]
    for cx, cy, cyaw in np.asarray(obstacles, dtype=float):
        margins.append(min(cube_distance(px, py, cx, cy, cyaw) for px, py in scanners) - COLLISION_RANGE)
        margins.append(min(math.hypot(px - cx, py - cy) for px, py in corners) - SAFETY_RADIUS)
        # two disjoint convex boxes are closest at a corner of one of them (neither box can span the other)
        margins.append(min(min(cube_distance(px, py, cx, cy, cyaw) for px, py in corners),
                           min(_rectangle_distance(px, py, x, y, yaw, ROBOT_SIZE[0] / 2, ROBOT_SIZE[1] / 2)
                               for px, py in cube_corners(cx, cy, cyaw))))
    return float(min(margins))


class MirNavEnv(gym.Env):
    """MiR100 goal reaching among 3 cubes in a 5.7 m x 7.7 m room, replicating robo-gym (module doc).

    ``max_steps`` (default 500): the truncation horizon (robo-gym's ``max_episode_steps``); ``action_scale``
    (default (0.5, 0.7)): linear (m/s) and angular (rad/s) command per unit action, clipped at the speed
    limits (1.0 m/s, 1.5 rad/s). A pickled env (a training checkpoint) rebuilds its PyBullet world.

    Observation ``[p, theta, v, w, lidar_1..lidar_16]`` (20-D float32); action in [-1, 1]^2 (clipped).
    ``reset(seed=..., options={...})`` accepts ``start_pose=(x, y, yaw)``, ``goal=(x, y)`` and
    ``obstacles`` (3 x (x, y, yaw); anywhere, so a cube parked outside the room is out of play);
    whatever is not given is drawn from the seeded generator (start and goal must lie inside the room).
    ``info``: ``x``, ``y``, ``yaw`` (robot pose), ``goal`` (2,), ``obstacles`` (3, 3), ``t`` (steps
    taken), ``collision``, ``is_success`` (goal reached) and ``final_status`` ("collision", "success",
    "max_steps_exceeded" or None); its arrays are fresh copies at every call.
    """

    metadata = {"render_modes": []}

    def __init__(self, max_steps: int = MAX_STEPS, action_scale=ACTION_SCALE):
        if int(max_steps) != max_steps or max_steps < 1:
            raise ValueError(f"max_steps must be an integer >= 1, got {max_steps}")
        scale = np.asarray(action_scale, dtype=float)
        if scale.shape != (2,) or not np.all(np.isfinite(scale)) or np.any(scale <= 0):
            raise ValueError(f"action_scale must be two finite positive numbers, got {action_scale}")
        self.max_steps, self.action_scale = int(max_steps), (float(scale[0]), float(scale[1]))
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        vel_hi = [MAX_VEL[0] + VEL_TOLERANCE, MAX_VEL[1] + VEL_TOLERANCE]
        high = np.array([P_MAX, np.pi, *vel_hi] + [LIDAR_MAX] * N_RAYS, dtype=np.float32)
        low = np.array([0.0, -np.pi, -vel_hi[0], -vel_hi[1]] + [0.0] * N_RAYS, dtype=np.float32)
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        origin, angle = lidar_geometry()
        height = np.full((N_RAYS, 1), LIDAR_HEIGHT - ROBOT_SIZE[2] / 2)  # relative to the box centre
        self._ray_from = np.hstack([origin, height])
        self._ray_to = np.hstack([origin + LIDAR_MAX * np.stack([np.cos(angle), np.sin(angle)], 1), height])
        self._client = pb.connect(pb.DIRECT)
        self._walls, self._robot, self._cubes = self._build_world()
        self.pose, self.v, self.w = (0.0, 0.0, 0.0), 0.0, 0.0
        self.goal, self.obstacles = np.zeros(2), np.zeros((N_OBSTACLES, 3))
        self._goal_xy, self._cube_poses = (0.0, 0.0), []
        self.t, self._prev_distance = 0, None

    def __getstate__(self):  # all but the PyBullet world
        return {k: v for k, v in self.__dict__.items() if k not in ("_client", "_walls", "_robot", "_cubes")}

    def __setstate__(self, state):  # the world rebuilt, with the cubes and the robot where they were
        self.__dict__.update(state, _client=pb.connect(pb.DIRECT))
        self._walls, self._robot, self._cubes = self._build_world()
        for bodies, (x, y, yaw) in zip(self._cubes[:len(self._cube_poses)], self._cube_poses):
            for body in bodies:
                self._place(body, x, y, CUBE_SIZE / 2, yaw)
        self._place(self._robot, *self.pose[:2], ROBOT_SIZE[2] / 2, self.pose[2])

    # ---- world -------------------------------------------------------------------------------------
    def _body(self, boxes, group, mesh=False):
        """A static body of boxes ``[(centre, half_extents), ...]``: box shapes, or one triangle mesh. Meshes make
        ``rayTestBatch`` exact up to box edges (Bullet rounds convex boxes' edges by its margin: mm errors); boxes
        make ``getClosestPoints`` exact at distance 0 (a mesh reports contact ~1 mm early). Each obstacle has
        both, the rays seeing only ``_RAY_GROUP``."""
        cid = self._client
        if mesh:
            corners = [(sx, sy, sz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
            vertices = [[c + k * h for c, k, h in zip(centre, corner, half, strict=True)]
                        for centre, half in boxes for corner in corners]
            indices = [8 * i + j for i in range(len(boxes)) for j in _BOX_TRIANGLES]
            shape = pb.createCollisionShape(pb.GEOM_MESH, vertices=vertices, indices=indices,
                                            flags=pb.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=cid)
        else:
            shape = pb.createCollisionShapeArray([pb.GEOM_BOX] * len(boxes),
                                                 halfExtents=[h for _, h in boxes],
                                                 collisionFramePositions=[c for c, _ in boxes],
                                                 physicsClientId=cid)
        body = pb.createMultiBody(0, shape, -1, (0, 0, 0), physicsClientId=cid)
        pb.setCollisionFilterGroupMask(body, -1, group, _RAY_GROUP, physicsClientId=cid)
        return body

    def _build_world(self):
        (hx, hy), h, t = ROOM_HALF, WALL_HEIGHT / 2, WALL_THICKNESS / 2
        walls = [((hx, 0, h), (t, hy + t, h)), ((-hx, 0, h), (t, hy + t, h)),
                 ((0, hy, h), (hx + t, t, h)), ((0, -hy, h), (hx + t, t, h))]
        cube = [((0, 0, 0), (CUBE_SIZE / 2,) * 3)]
        robot = self._body([((0, 0, 0), tuple(r / 2 for r in ROBOT_SIZE))], _ROBOT_GROUP)
        return ((self._body(walls, _SOLID_GROUP), self._body(walls, _RAY_GROUP, mesh=True)), robot,
                [(self._body(cube, _SOLID_GROUP), self._body(cube, _RAY_GROUP, mesh=True))
                 for _ in range(N_OBSTACLES)])

    def _place(self, body, x, y, z, yaw):
        quaternion = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
        pb.resetBasePositionAndOrientation(body, (x, y, z), quaternion, physicsClientId=self._client)

    # ---- layout ------------------------------------------------------------------------------------
    def _random_start(self):
        rng = self.np_random
        x = rng.uniform(-2.0, 2.0)
        y = rng.uniform(-START_BAND[1], -START_BAND[0]) if rng.random() < 0.5 else rng.uniform(*START_BAND)
        return x, y, rng.uniform(-np.pi, np.pi)

    def _random_goal(self, start_y):
        rng = self.np_random
        x = rng.uniform(-2.0, 2.0)
        y = rng.uniform(-START_BAND[1], -START_BAND[0]) if start_y > 0 else rng.uniform(*START_BAND)
        return x, y

    def _random_obstacles(self):
        rng = self.np_random
        return [(rng.uniform(*xs), rng.uniform(-1.0, 1.0), rng.uniform(-np.pi, np.pi)) for xs in OBSTACLE_X]

    @staticmethod
    def _option(options, key, shape, inside):
        value = np.asarray(options[key], dtype=float)
        if value.shape != shape or not np.all(np.isfinite(value)):
            raise ValueError(f"options[{key!r}] must be finite numbers of shape {shape}, "
                             f"got {options[key]!r}")
        xy = value.reshape(-1, shape[-1])[:, :2]
        if inside and np.any(np.abs(xy) >= INNER_HALF):
            raise ValueError(f"options[{key!r}] must lie inside the room |x| < {INNER_HALF[0]}, "
                             f"|y| < {INNER_HALF[1]}, got {options[key]!r}")
        return value

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"start_pose", "goal", "obstacles"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; use start_pose, goal, obstacles")
        start = (self._option(options, "start_pose", (3,), True) if "start_pose" in options
                 else self._random_start())
        goal = self._option(options, "goal", (2,), True) if "goal" in options else self._random_goal(start[1])
        obstacles = (self._option(options, "obstacles", (N_OBSTACLES, 3), False) if "obstacles" in options
                     else self._random_obstacles())
        self.pose = (float(start[0]), float(start[1]), float(wrap_angle(start[2])))
        self.goal = np.array(goal, dtype=float)
        self.obstacles = np.array(obstacles, dtype=float)
        self.goal.flags.writeable = self.obstacles.flags.writeable = False  # fixed for the episode
        self._goal_xy = (float(self.goal[0]), float(self.goal[1]))
        self._cube_poses = [tuple(map(float, row)) for row in self.obstacles]
        for bodies, (x, y, yaw) in zip(self._cubes, self.obstacles, strict=True):
            for body in bodies:
                self._place(body, x, y, CUBE_SIZE / 2, yaw)
        self._place(self._robot, *self.pose[:2], ROBOT_SIZE[2] / 2, self.pose[2])
        self.v = self.w = 0.0
        self.t, self._prev_distance = 0, None
        return self._observation(), self._info(False, False, None)

    # ---- sensing -----------------------------------------------------------------------------------
    def lidar(self) -> np.ndarray:
        """The 16 observed ranges (m) at the current pose: one ``rayTestBatch`` in the robot's frame."""
        hits = pb.rayTestBatch(self._ray_from, self._ray_to, parentObjectUniqueId=self._robot,
                               parentLinkIndex=-1, collisionFilterMask=_RAY_GROUP,
                               physicsClientId=self._client)
        ranges = np.fromiter((h[2] for h in hits), dtype=float, count=N_RAYS) * LIDAR_MAX
        return np.maximum(ranges, LIDAR_MIN)

    def in_contact(self) -> bool:
        """True if the robot box touches or overlaps a wall or a cube (``getClosestPoints``, distance 0)."""
        x, y, _ = self.pose
        cid, robot = self._client, self._robot
        if wall_distance(x, y) <= _HALF_DIAG and pb.getClosestPoints(robot, self._walls[0], 0.0,
                                                                     physicsClientId=cid):
            return True
        return any(math.hypot(x - cx, y - cy) <= _HALF_DIAG + _CUBE_HALF_DIAG
                   and pb.getClosestPoints(robot, solid, 0.0, physicsClientId=cid)
                   for (solid, _), (cx, cy, _) in zip(self._cubes, self._cube_poses, strict=True))

    def collided(self) -> bool:
        """robo-gym's collision tests (i)-(iii) of the module doc at the current pose."""
        x, y, yaw = self.pose
        scanners = to_room(x, y, yaw, _SCANNER_XY)
        if min(wall_distance(px, py) for px, py in scanners) < COLLISION_RANGE:
            return True
        for cx, cy, cyaw in self._cube_poses:
            if math.hypot(x - cx, y - cy) > _REACH:  # no scanner or corner of the robot can be close
                continue
            if min(cube_distance(px, py, cx, cy, cyaw) for px, py in scanners) < COLLISION_RANGE:
                return True
            if min(math.hypot(px - cx, py - cy) for px, py in box_corners(x, y, yaw)) <= SAFETY_RADIUS:
                return True
        return self.in_contact()

    def goal_polar(self) -> tuple[float, float]:
        """(distance, bearing in the robot frame) of the goal."""
        x, y, yaw = self.pose
        dx, dy = self._goal_xy[0] - x, self._goal_xy[1] - y
        return math.hypot(dx, dy), wrap_angle(math.atan2(dy, dx) - yaw)

    def _observation(self):
        p, theta = self.goal_polar()
        obs = np.empty(4 + N_RAYS, dtype=np.float32)
        obs[:4] = (p, theta, self.v, self.w)
        obs[4:] = self.lidar()
        return obs

    def _info(self, collision, success, status):
        x, y, yaw = self.pose
        return {"x": x, "y": y, "yaw": yaw, "goal": self.goal.copy(), "obstacles": self.obstacles.copy(),
                "t": self.t, "collision": collision, "is_success": success, "final_status": status}

    # ---- dynamics ----------------------------------------------------------------------------------
    def step(self, action):
        a = np.asarray(action, dtype=float).reshape(-1)
        if a.shape != (2,) or not (math.isfinite(a[0]) and math.isfinite(a[1])):
            raise ValueError(f"action must be 2 finite numbers, got {action!r}")
        a_lin, a_ang = min(max(float(a[0]), -1.0), 1.0), min(max(float(a[1]), -1.0), 1.0)
        v_cmd = min(max(a_lin * self.action_scale[0], -MAX_VEL[0]), MAX_VEL[0])
        w_cmd = min(max(a_ang * self.action_scale[1], -MAX_VEL[1]), MAX_VEL[1])
        self.v, dist = ramp(self.v, v_cmd, MAX_ACC[0])
        self.w, turn = ramp(self.w, w_cmd, MAX_ACC[1])
        x, y, yaw = self.pose
        chord = dist * (math.sin(turn / 2) / (turn / 2) if turn else 1.0)
        heading = yaw + turn / 2
        self.pose = (x + chord * math.cos(heading), y + chord * math.sin(heading),
                     wrap_angle(yaw + turn))
        self._place(self._robot, *self.pose[:2], ROBOT_SIZE[2] / 2, self.pose[2])
        self.t += 1

        distance = self.goal_polar()[0]
        progress = 0.0 if self._prev_distance is None else self._prev_distance - distance
        self._prev_distance = distance
        reward = PROGRESS_GAIN * progress - POWER_COST[0] * abs(a_lin) - POWER_COST[1] * abs(a_ang)
        collision, success, status = self.collided(), distance < GOAL_DISTANCE, None
        if collision:
            reward, status = COLLISION_REWARD, "collision"
        if success:
            reward, status = GOAL_REWARD, "success"
        terminated = collision or success
        truncated = not terminated and self.t >= self.max_steps
        if truncated:
            status = "max_steps_exceeded"
        info = self._info(collision, success, status)
        return self._observation(), float(reward), terminated, truncated, info

    def close(self):
        if self._client is not None and pb.isConnected(physicsClientId=self._client):
            pb.disconnect(physicsClientId=self._client)
        self._client = None
