"""2-D kinematic car overtaking a parked car (paper, Sec. 4.1 and App. "2D Driving Simulator").

The car follows the paper's kinematic model, integrated with explicit Euler at a fixed ``DT``::

    x' = v cos(theta) + N(0, s^2),   y' = v sin(theta) + N(0, s^2),
    v' = u1 u2,   theta' = v tan(psi),   psi' = u3

with u1 the pedal (acceleration), u2 the gear (+1 forward, -1 reverse) and u3 the steering rate.
The observation is the paper's state ``S_t = [x, y, theta, v, x', y', theta', v']`` (the
derivatives are the ones applied during the last step, noise included); the steering angle psi is
internal (it is ``atan(theta' / v)`` whenever v != 0).

Layout (units as in the paper): the workspace, which is also the drivable lane (shaded light
yellow in the paper's figure), is Box(30, 25) = [0, 30] x [0, 25]; a parked car (square, side 4)
stands in the lane between the start and the goal square (side 2). An episode terminates when the
car's centre comes within ``GOAL_TOL`` of the goal's centre (success), within ``CAR_RADIUS`` of the
parked car (collision) or leaves the workspace; it is truncated after ``HORIZON`` steps.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from peg_utils.experiments.shared import wrap_angle

#: Workspace = lane: (x_min, x_max, y_min, y_max), the paper's Box(30, 25).
WORKSPACE = (0.0, 30.0, 0.0, 25.0)
#: Start pose (x, y, theta) of the ego car, at rest.
START = (2.0, 6.0, 0.0)
#: Parked car: centre and half side of the square obstacle region H.
OBSTACLE_CENTER, OBSTACLE_HALF = (14.0, 6.0), 2.0
#: Goal square: centre and half side.
GOAL_CENTER, GOAL_HALF = (26.0, 6.0), 1.0
#: Goal tolerance delta of phi1 / phi4: reached when ||(x, y) - goal centre|| < GOAL_TOL.
GOAL_TOL = 1.0
#: Safe distance of phi2 (paper: dSafe = 3 units).
D_SAFE = 3.0
#: The car's body radius: d_obs < CAR_RADIUS is a collision with the parked car.
CAR_RADIUS = 1.0
DT = 0.1
HORIZON = 300
V_MIN, V_MAX = -2.0, 4.0
A_MAX = 2.0
STEER_RATE_MAX = 1.0
PSI_MAX = 0.5
#: Std of the noise on x' and y' (units / s).
NOISE_STD = 0.2
#: Half width of the uniform start perturbation in x and y (theta gets a tenth of it, in rad).
START_JITTER = 0.5

STATE_NAMES = ("x", "y", "theta", "v", "xdot", "ydot", "thetadot", "vdot")
#: Nominal range of each state dimension (used to scale states to [0, 1] for reward inference).
STATE_LOW = np.array([WORKSPACE[0], WORKSPACE[2], -np.pi, V_MIN, -V_MAX, -V_MAX, -V_MAX * np.tan(PSI_MAX),
                      -A_MAX], dtype=np.float32)
STATE_HIGH = np.array([WORKSPACE[1], WORKSPACE[3], np.pi, V_MAX, V_MAX, V_MAX, V_MAX * np.tan(PSI_MAX),
                       A_MAX], dtype=np.float32)
EVENTS = ("goal", "collision", "left_workspace")


def _box_distance(xy, center, half) -> np.ndarray:
    xy = np.asarray(xy, dtype=float)
    gap = np.maximum(np.abs(xy - np.asarray(center)) - half, 0.0)
    return np.hypot(gap[..., 0], gap[..., 1])


def obstacle_distance(xy) -> np.ndarray:
    """Euclidean distance d_obs of points (..., 2) to the parked-car square (0 inside it)."""
    return _box_distance(xy, OBSTACLE_CENTER, OBSTACLE_HALF)


def goal_distance(xy) -> np.ndarray:
    """Distance d_goal between points (..., 2) and the goal's centre."""
    xy = np.asarray(xy, dtype=float)
    return np.hypot(xy[..., 0] - GOAL_CENTER[0], xy[..., 1] - GOAL_CENTER[1])


def in_workspace(xy) -> np.ndarray:
    """Whether points (..., 2) lie in the workspace Box(30, 25) (boundary included)."""
    xy = np.asarray(xy, dtype=float)
    x0, x1, y0, y1 = WORKSPACE
    return (xy[..., 0] >= x0) & (xy[..., 0] <= x1) & (xy[..., 1] >= y0) & (xy[..., 1] <= y1)


def safe_path_length() -> float:
    """Length of the shortest start-to-goal path keeping d_obs >= D_SAFE, passing above the car.

    The path is tangent - arc - straight - arc - tangent around the parked car inflated by
    D_SAFE (a rounded square); it sets the deadline of phi4 (see `car2d.experiment`).
    """
    (cx, cy), h, r = OBSTACLE_CENTER, OBSTACLE_HALF, D_SAFE
    length = 2 * h  # the straight piece along the top, between the two corner arcs
    for end, corner in ((START[:2], (cx - h, cy + h)), (GOAL_CENTER, (cx + h, cy + h))):
        d = np.subtract(end, corner)
        dist = np.hypot(*d)
        # the two tangent points seen from the corner; the path uses the upper one
        touch = np.arctan2(d[1], d[0]) + np.array([-1.0, 1.0]) * np.arccos(r / dist)
        touch = touch[np.argmax(np.sin(touch))]
        arc = abs(np.angle(np.exp(1j * (touch - np.pi / 2))))
        length += np.sqrt(dist ** 2 - r ** 2) + r * arc
    return float(length)


class Car2DEnv(gym.Env):
    """Gymnasium env of the paper's 2-D driving scenario (module docstring).

    Parameters
    ----------
    noise_std : float, default NOISE_STD
        Std s of the Gaussian noise on x' and y'; 0 makes the dynamics deterministic.
    start_jitter : float, default START_JITTER
        Half width of the uniform perturbation of the start position (theta gets a tenth of it).
    horizon : int, default HORIZON
        Steps before truncation.

    Actions are ``Box(-1, 1, (3,))``: ``u1 = a0 * A_MAX``, ``u2 = +1 if a1 >= 0 else -1``,
    ``u3 = a2 * STEER_RATE_MAX`` (clipped to the box). The env's own reward is sparse: +1 on reaching
    the goal, -1 on a collision or leaving the workspace, 0 otherwise; ``info`` carries ``event``
    (one of EVENTS or None), ``is_success``, ``d_obs``, ``d_goal`` and ``psi``.
    ``reset(options={"state": (x, y, theta, v, psi)})`` starts from a given state instead.
    """

    metadata = {"render_modes": []}

    def __init__(self, noise_std: float = NOISE_STD, start_jitter: float = START_JITTER,
                 horizon: int = HORIZON):
        if not (np.isfinite(noise_std) and noise_std >= 0):
            raise ValueError(f"noise_std must be finite and >= 0, got {noise_std}")
        if not (np.isfinite(start_jitter) and start_jitter >= 0):
            raise ValueError(f"start_jitter must be finite and >= 0, got {start_jitter}")
        if int(horizon) != horizon or horizon < 1:
            raise ValueError(f"horizon must be a positive integer, got {horizon}")
        self.noise_std, self.start_jitter, self.horizon = float(noise_std), float(start_jitter), int(horizon)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(len(STATE_NAMES),), dtype=np.float32)
        self._pose = np.zeros(5)  # x, y, theta, v, psi
        self._rates = np.zeros(4)  # x', y', theta', v' of the last step
        self._steps = 0

    def _obs(self) -> np.ndarray:
        return np.concatenate([self._pose[:4], self._rates]).astype(np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if options and "state" in options:
            state = np.asarray(options["state"], dtype=float)
            if state.shape != (5,) or not np.isfinite(state).all():
                raise ValueError(f"options['state'] must be 5 finite numbers (x, y, theta, v, psi), got {state}")
            self._pose = state.copy()
        else:
            j = self.start_jitter
            jitter = self.np_random.uniform(-1.0, 1.0, size=3) * np.array([j, j, 0.1 * j])
            self._pose = np.array([*START, 0.0, 0.0]) + np.append(jitter, [0.0, 0.0])
        x, y, theta, v, psi = self._pose
        self._rates = np.array([v * np.cos(theta), v * np.sin(theta), v * np.tan(psi), 0.0])
        self._steps = 0
        return self._obs(), self._info(None)

    def _info(self, event) -> dict:
        xy = self._pose[:2]
        return {"event": event, "is_success": event == "goal", "d_obs": float(obstacle_distance(xy)),
                "d_goal": float(goal_distance(xy)), "psi": float(self._pose[4])}

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=float).reshape(3), -1.0, 1.0)
        u1, u2, u3 = a[0] * A_MAX, (1.0 if a[1] >= 0 else -1.0), a[2] * STEER_RATE_MAX
        x, y, theta, v, psi = self._pose
        noise = self.np_random.normal(0.0, self.noise_std, size=2) if self.noise_std > 0 else np.zeros(2)
        rates = np.array([v * np.cos(theta) + noise[0], v * np.sin(theta) + noise[1], v * np.tan(psi), u1 * u2])
        theta = wrap_angle(theta + DT * rates[2])
        self._pose = np.array([x + DT * rates[0], y + DT * rates[1], theta,
                               np.clip(v + DT * rates[3], V_MIN, V_MAX),
                               np.clip(psi + DT * u3, -PSI_MAX, PSI_MAX)])
        self._rates = rates
        self._steps += 1
        xy = self._pose[:2]
        if obstacle_distance(xy) < CAR_RADIUS:
            event = "collision"
        elif not in_workspace(xy):
            event = "left_workspace"
        elif goal_distance(xy) < GOAL_TOL:
            event = "goal"
        else:
            event = None
        reward = 1.0 if event == "goal" else -1.0 if event else 0.0
        truncated = event is None and self._steps >= self.horizon
        return self._obs(), reward, event is not None, truncated, self._info(event)


def draw_layout(ax=None, show_safe=True, title=None, lane=True):
    """Draw the lane (= workspace), the parked car (purple), the goal (yellow) and the start.

    Parameters
    ----------
    ax : matplotlib Axes, optional
    show_safe : bool
        Also draw the D_SAFE contour around the parked car (dashed): its hindrance region.
    title : str, optional
    lane : bool
        Fill the lane; False draws only its border and the goal's outline, so that a reward map
        underneath stays visible.

    Returns
    -------
    matplotlib Axes
    """
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyBboxPatch, Rectangle

    if ax is None:
        _, ax = plt.subplots(figsize=(5, 4))
    x0, x1, y0, y1 = WORKSPACE
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor="#fff6c8" if lane else "none", edgecolor="k", lw=1,
                           zorder=0 if lane else 2))
    (ox, oy), h = OBSTACLE_CENTER, OBSTACLE_HALF
    ax.add_patch(Rectangle((ox - h, oy - h), 2 * h, 2 * h, color="#7b3fa0", zorder=2, label="parked car"))
    if show_safe:
        r = D_SAFE
        ax.add_patch(FancyBboxPatch((ox - h, oy - h), 2 * h, 2 * h, boxstyle=f"round,pad={r}", fill=False,
                                    ls="--", ec="#7b3fa0", lw=1, zorder=2, label=f"d_obs = {D_SAFE:g}"))
    (gx, gy), g = GOAL_CENTER, GOAL_HALF
    ax.add_patch(Rectangle((gx - g, gy - g), 2 * g, 2 * g, facecolor="#f2c200" if lane else "none", edgecolor="#f2c200",
                           lw=1 if lane else 2, zorder=2, label="goal"))
    ax.plot(*START[:2], marker="o", color="k", ms=5, zorder=3, label="start")
    ax.set_xlim(x0 - 1, x1 + 1)
    ax.set_ylim(y0 - 1, y1 + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    if title:
        ax.set_title(title, fontsize=10)
    return ax
