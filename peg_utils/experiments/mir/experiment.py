"""MiR100 navigation experiment (Sec. 4.2, App. "MiR100 Navigation Experiment"): specs, rewards, agents.

Specs (rtamt, standard robustness at t = 0, dt = 0.1 s) over signals computed from a demonstration's
20-D states ``[p, theta, v, w, lidar_1..16]``, its poses and layout, and its time stamps ``t`` (s):

- phi_g ``eventually(p <= 0.2)``: reach the goal (delta = the env's goal tolerance).
- phi_v ``always(v >= -1.0 and v <= 1.0)`` and phi_w ``always(w >= -1.5 and w <= 1.5)``: the
  MiR100's speed limits (m/s, rad/s; "the limits conform to the robot's capabilities").
- phi_s ``always(clearance > 0)``: clearance = `env.safety_clearance` of the robot's pose, the margin
  (m) to robo-gym's collision tests: the scanners' range to the nearest surface minus the 0.15 m
  collision range (the minimum over all 1012 beams that robo-gym's test reads, not only the 16
  observed ones, which can all stay above 0.15 m while the robot hits a cube), a corner's distance to
  a cube centre minus 0.40 m, and the footprint's gap to any wall or cube. It is < 0 exactly when the
  env reports a collision. (The paper writes x_t^i > 0 over the lidar readings, i.e. no contact.)
- phi_t ``eventually(p <= 0.2 and t >= T_min and t <= T_max)``: "reach the goal in a reasonable
  time". The paper's ``F(T_min <= t <= T_max)`` over a plain time signal would be met by any episode
  lasting past T_min, including a time-out, so we read it as "at the goal at some t in
  [T_min, T_max]". T_min, T_max = mean -+ 2 std (s, T_min >= 0) of the good demonstrations' durations
  (the paper: "obtained from the average lengths of good demonstrations").

Normalisation (`SCALES`): ``tanh(rho / scale)`` with the scale of each spec's own threshold or margin,
fixed before looking at the data: 0.2 m for phi_g and phi_t (the goal tolerance), 0.5 m/s for phi_v
and 0.7 rad/s for phi_w (the action scales: a demo that never exceeds the commanded maximum keeps
0.5 m/s, 0.8 rad/s of margin), 0.15 m for phi_s (the collision range).

Rewards: LfD-STL as reconstructed in `rewards` (docs/design.md, section 6) with the eq. 2 weights of the learned
DAG, an MLP (``Config.reward_hidden``; the paper's 2 x 512) on the 20-D state scaled by the env's observation
bounds.

Agents: PPO (sb3 defaults but ``Config.ppo``) and TD3 standing in for D4PG (sb3 has no D4PG) with the paper's
table where TD3 has the knob (``Config.td3``); ``Config.td3_envs`` envs play D4PG's parallel actors and one
gradient step per vec-env step its single learner. Every setting comes from the run's Config, and the
budgets' Configs and their settings are in `budgets`. On the PeGLearn reward the env's reward is replaced by
the learned reward of the state reached, under the terminal-state rule of
`peg_utils.rl.sb3.LearnedRewardVecEnv` at gamma; the expert agents see the env's reward. The runs
(agent x seed) are in `agents`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from peg_utils.peglearn import PerformanceGraph
from peg_utils.rewards import LfDSTLRewards, lfdstl_continuous
from peg_utils.stl import Spec, normalize, score_matrix

from . import env as mir_nav
from .env import DT, MirNavEnv

SPEC_NAMES = ("phi_g", "phi_v", "phi_w", "phi_s", "phi_t")
SCALES = {"phi_g": 0.2, "phi_v": 0.5, "phi_w": 0.7, "phi_s": 0.15, "phi_t": 0.2}
#: Alg. 1/2 threshold on the tanh-normalised scores (as for the 2-D car; the paper gives none).
EPS = 0.1


@dataclass(frozen=True, kw_only=True)
class Config:
    """Everything notebook 03 sets: the budget's sizes and the fixed settings, recorded in metrics.json."""

    ppo_steps: int                  # env steps per PPO agent
    td3_steps: int                  # env steps per TD3 agent
    max_epochs: int                 # cap on the reward MLP's epochs
    episodes: int                   # test episodes per agent
    bench_steps: int                # env steps of the speed benchmark
    seeds: int                      # training seeds per agent (the PeGLearn reward is fitted once per seed)
    curve_points: int = 10          # learning-curve checkpoints per run
    curve_episodes: int = 20        # fixed test layouts per checkpoint
    eps: float = EPS
    scales: dict = field(default_factory=lambda: dict(SCALES))
    reward_hidden: tuple            # the reward MLP's hidden widths
    gamma: float                    # PPO's, TD3's and the learned-reward env's terminal rule
    ppo_envs: int                   # training envs per PPO agent
    td3_envs: int                   # training envs per TD3 agent (one gradient step per vec-env step)
    ppo: dict                       # PPO's settings beyond sb3's defaults, e.g. batch_size, n_steps, n_epochs
    td3: dict                       # TD3's settings, with action_noise: the Gaussian exploration noise's sigma


#: Test layouts: seeds TEST_SEED .. TEST_SEED + 99 (the demos used 10_000 + k, training envs 0 + k).
TEST_SEED = 50_000


def time_limits(durations) -> tuple[float, float]:
    """(T_min, T_max) in s: mean -+ 2 std of the good demonstrations' durations, rounded to dt."""
    d = np.asarray(durations, dtype=float)
    if d.ndim != 1 or d.size < 2 or not np.isfinite(d).all():
        raise ValueError(f"need >= 2 finite durations of good demonstrations, got {durations!r}")
    mean, std = d.mean(), d.std(ddof=1)
    return round(max(0.0, mean - 2 * std), 1), round(mean + 2 * std, 1)


def make_specs(t_min: float, t_max: float) -> list[Spec]:
    """The five specs of the module docstring, phi_t with the limits (s)."""
    if not 0 <= t_min < t_max:
        raise ValueError(f"need 0 <= t_min < t_max, got {t_min}, {t_max}")
    d, (vmax, wmax) = mir_nav.GOAL_DISTANCE, mir_nav.MAX_VEL
    return [
        Spec("phi_g", f"eventually(p <= {d})", ("p",), "eventually reach the goal"),
        Spec("phi_v", f"always(v >= {-vmax} and v <= {vmax})", ("v",), "linear velocity limits"),
        Spec("phi_w", f"always(w >= {-wmax} and w <= {wmax})", ("w",), "angular velocity limits"),
        Spec("phi_s", "always(clearance > 0)", ("clearance",), "always avoid obstacles"),
        Spec("phi_t", f"eventually(p <= {d} and t >= {t_min} and t <= {t_max})", ("p", "t"),
             "reach the goal in a reasonable time"),
    ]


def trace(demo) -> dict:
    """Signals p, v, w, clearance (m) and t (s) of one demonstration (``states`` (L, 20), ``pose`` (L, 3),
    ``obstacles`` (3, 3), as `demos.load_demos` returns them)."""
    s, pose = np.asarray(demo["states"], dtype=float), np.asarray(demo["pose"], dtype=float)
    if s.ndim != 2 or s.shape[1] != 20:
        raise ValueError(f"states must be (L, 20), got {s.shape}")
    if pose.shape != (len(s), 3):
        raise ValueError(f"pose must be ({len(s)}, 3) like the states, got {pose.shape}")
    clearance = [mir_nav.safety_clearance(x, y, yaw, demo["obstacles"]) for x, y, yaw in pose]
    return {"p": s[:, 0], "v": s[:, 2], "w": s[:, 3], "clearance": np.array(clearance),
            "t": np.round(np.arange(len(s)) * DT, 10)}


def demo_durations(demos) -> np.ndarray:
    """Durations (s) of the successful demonstrations (L - 1 steps of dt each)."""
    return np.array([(len(d["states"]) - 1) * DT for d in demos if d["outcome"] == "success"])


def score_demos(demos, specs, names=None, scales=SCALES) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Raw robustness Z (m, 5) of every demo and its tanh normalisation with ``scales`` (spec -> scale)."""
    raw = score_matrix(specs, [trace(d) for d in demos], dt=DT, names=names)
    return raw, normalize(raw, "tanh", scale=dict(scales))


def state_bounds() -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of `MirNavEnv`'s observation space: the reward MLP's input scaling."""
    env = MirNavEnv()
    try:
        return env.observation_space.low.copy(), env.observation_space.high.copy()
    finally:
        env.close()


def peglearn_reward(demos, Z, graph: PerformanceGraph, *, hidden: tuple, seed: int = 0,
                    **fit_kwargs) -> LfDSTLRewards:
    """LfD-STL rewards for ``graph`` over the 20-D state (`rewards.lfdstl_continuous`), scaled by the
    env's observation bounds, with an MLP of ``hidden`` widths. ``seconds`` covers scores and the MLP."""
    return lfdstl_continuous(graph, Z, [d["states"] for d in demos], *state_bounds(), hidden=tuple(hidden),
                             seed=seed, **fit_kwargs)


def make_venv(algo: str, reward_fn=None, reward_range=None, seed: int = 0, *, n_envs: int, gamma: float):
    """``n_envs`` training envs (a Config's ``ppo_envs`` / ``td3_envs``): the expert reward (``reward_fn=None``)
    or the learned one under the terminal-state rule of `peg_utils.rl.sb3.LearnedRewardVecEnv` at the
    agent's ``gamma`` (``reward_range``: the demonstrated states')."""
    from stable_baselines3.common.env_util import make_vec_env

    from peg_utils.rl.sb3 import LearnedRewardVecEnv

    venv = make_vec_env(MirNavEnv, n_envs=n_envs, seed=seed)
    return venv if reward_fn is None else LearnedRewardVecEnv(venv, reward_fn, gamma, reward_range)


def train_agent(algo: str, reward_fn, reward_range, timesteps: int, seed: int = 0, progress: bool = True,
                callback=None, *, gamma: float, n_envs: int, td3: dict, ppo: dict, checkpoint=None):
    """Train PPO (sb3 defaults but ``gamma`` and ``ppo``) or TD3 (``td3`` with ``action_noise``, the Gaussian
    exploration noise's sigma) on the expert (``reward_fn=None``) or a learned reward; the settings are a
    Config's (`budgets`). With a ``checkpoint`` file the training resumes from it (`peg_utils.rl.sb3.train`)."""
    from peg_utils.rl.sb3 import train

    if algo not in ("PPO", "TD3"):
        raise ValueError(f"algo must be 'PPO' or 'TD3', got {algo!r}")
    venv = make_venv(algo, reward_fn, reward_range, seed, n_envs=n_envs, gamma=gamma)
    kwargs = {"gamma": gamma}
    if algo == "PPO":
        kwargs.update(ppo)
    if algo == "TD3":
        from stable_baselines3.common.noise import NormalActionNoise

        settings = dict(td3)
        sigma = settings.pop("action_noise")
        kwargs.update(settings, buffer_size=min(1_000_000, int(timesteps)),
                      action_noise=NormalActionNoise(np.zeros(2), sigma * np.ones(2)))
    return train(algo, venv, timesteps, seed=seed, desc=algo, progress=progress, callback=callback,
                 checkpoint=checkpoint, **kwargs)


def map_layout(seed: int = TEST_SEED) -> dict:
    """The reward maps' fixed layout: goal and cubes of test layout ``seed``."""
    env = MirNavEnv()
    try:
        _, info = env.reset(seed=seed)
    finally:
        env.close()
    return {"goal": info["goal"], "obstacles": info["obstacles"]}


def map_states(layout: dict, yaw: float = np.pi / 2, nx: int = 58, ny: int = 78):
    """States (ny, nx, 20) with the robot at rest with heading ``yaw`` at each (x, y) of a grid over
    the room, lidar cast by the env; ``free`` (ny, nx) is False where the pose is in collision."""
    hx, hy = mir_nav.INNER_HALF
    xs = np.linspace(-hx + 0.05, hx - 0.05, nx)
    ys = np.linspace(-hy + 0.05, hy - 0.05, ny)
    states = np.empty((ny, nx, 20), dtype=np.float32)
    free = np.empty((ny, nx), dtype=bool)
    env = MirNavEnv()
    try:
        for i, y in enumerate(ys):
            for j, x in enumerate(xs):
                states[i, j], _ = env.reset(options={"start_pose": (x, y, yaw), **layout})
                free[i, j] = not env.collided()
    finally:
        env.close()
    return states, free, (xs[0], xs[-1], ys[0], ys[-1])


def reward_maps(model, layout: dict, yaw: float = np.pi / 2, nx: int = 58, ny: int = 78) -> dict:
    """Learned reward and the expert's progress potential -50 p over the (x, y) grid (NaN in collision).

    The expert reward is 50 (p_prev - p) per step minus the power cost, so its return over a path is
    the drop of the potential -50 p along it (plus -200 / +100 at a collision / the goal): the map of
    -50 p is what the expert reward ranks states by.
    """
    states, free, extent = map_states(layout, yaw, nx, ny)
    learned = model(states.reshape(-1, 20)).reshape(free.shape)
    expert = -mir_nav.PROGRESS_GAIN * states[..., 0].astype(float)
    return {"learned": np.where(free, learned, np.nan), "expert": np.where(free, expert, np.nan),
            "extent": extent, "free": free}


def draw_layout(ax, goal, obstacles, title=None):
    """The room's interior, the three cubes (red) and the goal (green disc of radius 0.2 m)."""
    from matplotlib.patches import Circle, Polygon, Rectangle

    hx, hy = mir_nav.INNER_HALF
    ax.add_patch(Rectangle((-hx, -hy), 2 * hx, 2 * hy, fill=False, ec="k", lw=1.5))
    for x, y, yaw in np.asarray(obstacles):
        ax.add_patch(Polygon(mir_nav.cube_corners(x, y, yaw), closed=True, fc="tab:red", ec="darkred", alpha=0.8))
    ax.add_patch(Circle(tuple(goal), mir_nav.GOAL_DISTANCE, fc="tab:green", ec="darkgreen", zorder=5))
    ax.set_xlim(-hx - 0.1, hx + 0.1)
    ax.set_ylim(-hy - 0.1, hy + 0.1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title:
        ax.set_title(title)
