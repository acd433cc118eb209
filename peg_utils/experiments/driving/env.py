"""A straight multi-lane highway with traffic: the stand-in for the paper's CARLA scenario (Sec. 4.3).

The ego car is a kinematic bicycle (rear-axle reference point) integrated with explicit Euler at
10 Hz; the other vehicles keep their lane centre and follow a seeded speed profile
``v(t) = v0 + amp * sin(2 pi t / period + phase)``. The road runs along +x; lane k (0 = rightmost)
has its centre line at ``y = (k + 1/2) * LANE_WIDTH``.

Signals (App. "CARLA-AMT Survey"), exposed every step by `HighwayEnv.signals`:

- ``d_lane``: lateral distance of the ego to the target lane's centre line (m, >= 0);
- ``heading_error``: ego heading minus the lane direction, wrapped to (-pi, pi] (rad);
- ``speed``: ego speed (m/s);
- ``safety_flag``: 1 when a vehicle is ahead of the ego in the lane the ego occupies with a
  bumper-to-bumper gap below ``SAFE_DISTANCE`` (15 m, as in gym-carla), else 0.

The environment defines no task reward (``step`` returns 0.0): in the paper the reward is what is
learned from the demonstrations. An episode terminates on a collision (gap <= 0) or when the ego's
reference point leaves the road, and is truncated after ``max_steps``.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from peg_utils import paper
from peg_utils.experiments.shared import wrap_angle

DT = 0.1                      # s, 10 Hz
LANE_WIDTH = paper.DRIVING_LANE_WIDTH.value  # m, a US highway lane (12 ft)
VEHICLE_LENGTH = 4.5          # m, every vehicle
WHEELBASE = 2.8               # m, ego
SAFE_DISTANCE = paper.DRIVING_SAFE_DISTANCE.value  # m, the safety margin of phi3
MPH = 0.44704                 # m/s per mile per hour
SPEED_LIMIT = paper.DRIVING_SPEED_LIMIT_MPH.value * MPH  # m/s, 65 mph = 29.0576 m/s (phi2)
LANE_TOLERANCE = paper.DRIVING_LANE_TOLERANCE.value  # m, phi1: within 1 ft of the lane centre
MAX_STEER = 0.5               # rad
ACCEL_RANGE = (-8.0, 3.0)     # m/s^2
NO_LEAD_GAP = 200.0           # m, reported gap when no vehicle is ahead in the ego's lane
SIGNALS = ("d_lane", "heading_error", "speed", "safety_flag")


@dataclass(frozen=True)
class Vehicle:
    """Another road user: fixed lane, initial position and a sinusoidal speed profile (m, m/s, s)."""

    lane: int
    x0: float
    v0: float
    amp: float = 0.0
    period: float = 20.0
    phase: float = 0.0

    def __post_init__(self):
        if not (self.v0 >= 0 and 0 <= self.amp <= self.v0 and self.period > 0):
            raise ValueError(f"vehicle needs v0 >= 0, 0 <= amp <= v0 and period > 0, got {self}")

    def speed(self, t):
        """Speed at time(s) t (s)."""
        return self.v0 + self.amp * np.sin(2 * np.pi * np.asarray(t) / self.period + self.phase)

    def position(self, t):
        """x at time(s) t: x0 plus the exact integral of the speed profile."""
        w = 2 * np.pi / self.period
        t = np.asarray(t)
        return self.x0 + self.v0 * t - self.amp / w * (np.cos(w * t + self.phase) - np.cos(self.phase))


def lane_centre(lane, lane_width: float = LANE_WIDTH):
    """y of the centre line of lane(s) ``lane`` (0 = rightmost)."""
    return (np.asarray(lane) + 0.5) * lane_width


def lane_of(y, n_lanes: int, lane_width: float = LANE_WIDTH):
    """Index of the lane containing lateral position(s) y, clipped to the road's lanes."""
    return np.clip(np.floor(np.asarray(y) / lane_width), 0, n_lanes - 1).astype(int)


def lead_vehicle(ego_x: float, ego_y: float, others_x, others_lane, n_lanes: int,
                 lane_width: float = LANE_WIDTH) -> tuple[float, int | None]:
    """(bumper-to-bumper gap in m, index) of the nearest vehicle ahead in the ego's lane.

    A vehicle is ahead when its reference point is ahead of the ego's; a gap <= 0 is a collision.
    Without such a vehicle the result is ``(NO_LEAD_GAP, None)``.
    """
    others_x = np.asarray(others_x, dtype=float)
    same = (np.asarray(others_lane) == lane_of(ego_y, n_lanes, lane_width)) & (others_x > ego_x)
    if not same.any():
        return NO_LEAD_GAP, None
    k = int(np.flatnonzero(same)[np.argmin(others_x[same])])
    return float(others_x[k] - ego_x - VEHICLE_LENGTH), k


def safety_flag(gap: float, safe_distance: float = SAFE_DISTANCE) -> int:
    """1 if the gap to the lead vehicle is below the safety margin (phi3's signal), else 0."""
    return int(gap < safe_distance)


class HighwayEnv(gym.Env):
    """Kinematic multi-lane highway at 10 Hz with a lead vehicle and traffic (seeded).

    Parameters
    ----------
    n_lanes : int, default 3
    target_lane : int, default 1
        Lane whose centre line ``d_lane`` and ``heading_error`` refer to.
    max_steps : int, default 300
        Truncation horizon (300 steps = 30 s).

    Observation: ``[lateral offset to the target centre (m, signed, + = left), heading error (rad),
    speed (m/s), safety flag, gap to the lead vehicle (m), lead speed (m/s)]``; action:
    ``[steering angle (rad), acceleration (m/s^2)]``, clipped to the physical limits.

    ``reset(seed=..., options={...})`` accepts ``ego=(x, y, heading, speed)`` and ``traffic=[Vehicle,
    ...]``; without ``traffic`` a lead vehicle 30-60 m ahead at 22-27 m/s and one vehicle in each
    other lane are drawn from the seeded generator.
    """

    metadata = {"render_modes": []}

    def __init__(self, n_lanes: int = 3, target_lane: int = 1, max_steps: int = 300):
        if int(n_lanes) < 1:
            raise ValueError(f"n_lanes must be >= 1, got {n_lanes}")
        if not 0 <= int(target_lane) < int(n_lanes):
            raise ValueError(f"target_lane must be in 0..{int(n_lanes) - 1}, got {target_lane}")
        if int(max_steps) < 1:
            raise ValueError(f"max_steps must be >= 1, got {max_steps}")
        self.n_lanes, self.target_lane, self.max_steps = int(n_lanes), int(target_lane), int(max_steps)
        self.action_space = gym.spaces.Box(np.array([-MAX_STEER, ACCEL_RANGE[0]], dtype=np.float32),
                                           np.array([MAX_STEER, ACCEL_RANGE[1]], dtype=np.float32))
        high = np.array([n_lanes * LANE_WIDTH, np.pi, 100.0, 1.0, NO_LEAD_GAP, 100.0], dtype=np.float32)
        low = np.array([-n_lanes * LANE_WIDTH, -np.pi, 0.0, 0.0, -NO_LEAD_GAP, 0.0], dtype=np.float32)
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.traffic: list[Vehicle] = []
        self.state = np.zeros(4)
        self.t = 0

    def _random_traffic(self, ego_x: float) -> list[Vehicle]:
        rng = self.np_random
        cars = [Vehicle(self.target_lane, ego_x + VEHICLE_LENGTH + rng.uniform(30, 60), rng.uniform(22, 27),
                        rng.uniform(0, 1.5), rng.uniform(15, 30), rng.uniform(0, 2 * np.pi))]
        cars += [Vehicle(k, ego_x + rng.uniform(-40, 80), rng.uniform(22, 30)) for k in range(self.n_lanes)
                 if k != self.target_lane]
        return cars

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = dict(options or {})
        x, y, psi, v = options.get("ego", (0.0, float(lane_centre(self.target_lane)), 0.0, 25.0))
        if v < 0:
            raise ValueError(f"initial ego speed must be >= 0, got {v}")
        self.state = np.array([x, y, psi, v], dtype=float)
        traffic = options.get("traffic")
        self.traffic = list(self._random_traffic(x) if traffic is None else traffic)
        for car in self.traffic:
            if not 0 <= car.lane < self.n_lanes:
                raise ValueError(f"vehicle lane {car.lane} is not in 0..{self.n_lanes - 1}")
        self.t = 0
        return self._obs(), {"signals": self.signals()}

    def others(self, t: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x, lane, speed) arrays of the other vehicles at time t (default: now)."""
        t = self.t * DT if t is None else t
        xs = np.array([float(c.position(t)) for c in self.traffic])
        lanes = np.array([c.lane for c in self.traffic], dtype=int)
        return xs, lanes, np.array([float(c.speed(t)) for c in self.traffic])

    def lead(self) -> tuple[float, float]:
        """(gap in m, speed in m/s) of the vehicle ahead in the ego's lane, else (NO_LEAD_GAP, ego speed)."""
        xs, lanes, speeds = self.others()
        x, y, _, v = self.state
        gap, k = lead_vehicle(x, y, xs, lanes, self.n_lanes)
        return gap, float(v if k is None else speeds[k])

    def signals(self) -> dict[str, float]:
        """The paper's four signals at the current step (see module docstring)."""
        _, y, psi, v = self.state
        return {"d_lane": float(abs(y - lane_centre(self.target_lane))),
                "heading_error": float(wrap_angle(psi)), "speed": float(v),
                "safety_flag": float(safety_flag(self.lead()[0]))}

    def _obs(self) -> np.ndarray:
        _, y, psi, v = self.state
        gap, lead_speed = self.lead()
        return np.array([y - lane_centre(self.target_lane), wrap_angle(psi), v, safety_flag(gap),
                         gap, lead_speed], dtype=np.float32)

    def step(self, action):
        steer, accel = np.clip(np.asarray(action, dtype=float).reshape(2), self.action_space.low,
                               self.action_space.high)
        x, y, psi, v = self.state
        self.state = np.array([x + v * np.cos(psi) * DT, y + v * np.sin(psi) * DT,
                               psi + v / WHEELBASE * np.tan(steer) * DT, max(0.0, v + accel * DT)])
        self.t += 1
        gap = self.lead()[0]
        off_road = not 0.0 <= self.state[1] <= self.n_lanes * LANE_WIDTH
        terminated = bool(gap <= 0.0 or off_road)
        info = {"signals": self.signals(), "gap": gap, "collision": gap <= 0.0, "off_road": off_road,
                "x": float(self.state[0]), "y": float(self.state[1])}
        return self._obs(), 0.0, terminated, self.t >= self.max_steps, info
