"""Notebook 02 (2-D car, paper Sec. 4.1): specs, DAGs, reward inference and reward maps.

Specs (main-text numbering of Sec. 4.1; the appendix numbers the same formulas differently), in
rtamt syntax over the signals of a `car2d.demos` trace, distances in the layout's units:

* phi1 reach the goal: ``eventually(d_goal < GOAL_TOL)``
* phi2 avoid the parked car: ``always(d_obs >= D_SAFE)`` (dSafe = 3)
* phi3 stay in the workspace Box(30, 25): ``always(x >= 0 and x <= 30 and y >= 0 and y <= 25)``
* phi4 reach the goal fast: ``eventually[0:T_FAST](d_goal < GOAL_TOL)``

T_FAST is the time of the shortest lawful drive, the 2-D analogue of the grid world's BFS bound:
accelerate at A_MAX from rest to V_REF = 0.75 V_MAX (fast but in control) and follow the shortest
path that keeps d_obs >= dSafe (`car2d.safe_path_length`, 26.5 units); rounded up to the sampling
period this is 9.6 s. All robustness values are distances in the same unit, so they are
tanh-normalised with one common scale of 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from peg_utils import paper
from peg_utils.io import select_config
from peg_utils.peglearn import PerformanceGraph
from peg_utils.rewards import LfDSTLRewards, lfdstl_continuous
from peg_utils.stl import Spec, normalize, score_matrix

from . import env as car2d

V_REF = 0.75 * car2d.V_MAX
#: Deadline of phi4 (s): full throttle from rest to V_REF, then V_REF along the shortest safe path.
T_FAST = round(math.ceil(round((car2d.safe_path_length() / V_REF + V_REF / (2 * car2d.A_MAX)) / car2d.DT, 6))
               * car2d.DT, 10)

#: tanh scale of the robustness normalisation (one for all four specs).
TANH_SCALE = 1.0


def make_specs(t_fast: float = T_FAST, delta: float = car2d.GOAL_TOL) -> tuple[Spec, ...]:
    """The four specs, with goal tolerance ``delta`` (phi1, phi4) and phi4's deadline ``t_fast`` (s)."""
    if not (delta > 0 and t_fast > 0):
        raise ValueError(f"delta and t_fast must be > 0, got {delta}, {t_fast}")
    return (
        Spec("phi1", f"eventually(d_goal < {delta})", ("d_goal",), "reach the goal"),
        Spec("phi2", f"always(d_obs >= {car2d.D_SAFE})", ("d_obs",), "avoid the parked car (d_obs >= 3)"),
        Spec("phi3", "always((x >= {}) and (x <= {}) and (y >= {}) and (y <= {}))".format(*car2d.WORKSPACE),
             ("x", "y"), "stay in the workspace Box(30, 25)"),
        Spec("phi4", f"eventually[0:{t_fast}](d_goal < {delta})", ("d_goal",), f"reach the goal within {t_fast} s"),
    )


SPECS = make_specs()
SPEC_NAMES = tuple(s.name for s in SPECS)


def score_demos(demos, names=None, t_fast: float = T_FAST,
                tanh_scale: float = TANH_SCALE) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Raw robustness Z of every demo on the specs (phi4's deadline ``t_fast``) and its tanh
    normalisation at ``tanh_scale``, both (m, 4)."""
    raw = score_matrix(make_specs(t_fast), list(demos), dt=car2d.DT, names=names)
    return raw, normalize(raw, "tanh", scale=tanh_scale)


#: The paper's learned DAG (`peg_utils.paper`, Sec. 4.1, Fig. "Results for the 2-D autonomous driving simulator" (a)).
PAPER_EDGES = paper.CAR2D_EDGES.value
PAPER_GRAPH = PerformanceGraph.from_edges(SPEC_NAMES, PAPER_EDGES)
PAPER_REWARD_SECONDS = paper.CAR2D_REWARD_SECONDS.value
#: The LfD-STL user DAG: hard specs first (App.: the goal "depends on" obstacle and workspace), then
#: the goal, then reaching it fast.
USER_EDGES = (("phi2", "phi1"), ("phi3", "phi1"), ("phi1", "phi4"))
USER_GRAPH = PerformanceGraph.from_edges(SPEC_NAMES, USER_EDGES)
#: Hidden widths of the reward MLP: two ReLU layers of 200 neurons (paper, App. "2D Driving Simulator").
REWARD_HIDDEN = (200, 200)
#: Alg. 1/2 threshold on the tanh-normalised scores, fixed before looking at the data: 5% of the
#: (-1, 1) range; the paper gives no value for this domain (its DAG leaves phi2, phi3 unordered,
#: which at eps = 0 would need exactly equal means).
EPS = 0.1
#: Values of the non-positional state dims in the reward maps: heading along the lane, the good
#: demonstrations' typical speed, so x' = v and the other rates 0.
MAP_FIXED = {"theta": 0.0, "v": 2.5, "xdot": 2.5, "ydot": 0.0, "thetadot": 0.0, "vdot": 0.0}
#: PPO settings (sb3 defaults otherwise); the terminal-state rule is `peg_utils.rl.sb3.LearnedRewardVecEnv`'s.
PPO_KWARGS = {"n_steps": 256, "batch_size": 256, "gamma": 0.99}
N_ENVS = 4


@dataclass(frozen=True)
class Config:
    """Everything notebook 02 sets: the budget's sizes and the fixed settings, recorded in metrics.json."""

    max_epochs: int                 # cap on the reward MLP's epochs (early stopping decides below it)
    timesteps: int                  # PPO env steps per run
    episodes: int                   # evaluation episodes per run
    seeds: int                      # training seeds per DAG (reward MLP and PPO)
    curve_points: int = 10          # learning-curve checkpoints per run
    curve_episodes: int = 20        # fixed episodes per checkpoint
    eps: float = EPS
    tanh_scale: float = TANH_SCALE
    t_fast: float = T_FAST
    reward_hidden: tuple = REWARD_HIDDEN
    ppo: dict = field(default_factory=lambda: dict(PPO_KWARGS))  # its gamma is also the terminal rule's
    n_envs: int = N_ENVS

    def __post_init__(self):
        if "gamma" not in self.ppo:
            raise ValueError("Config.ppo needs 'gamma': PPO and the learned-reward env's terminal rule share it")


CONFIGS = {"fast": Config(max_epochs=5, timesteps=2_048, episodes=3, seeds=2, curve_points=2, curve_episodes=1),
           "full": Config(max_epochs=200, timesteps=600_000, episodes=100, seeds=5)}


def config(budget: str | None = None) -> Config:
    """The configuration of a budget ("fast" or "full"; default the current PEG_BUDGET)."""
    return select_config(CONFIGS, budget)


def demo_state_arrays(demos) -> list[np.ndarray]:
    """The (L, 8) state arrays [x, y, theta, v, x', y', theta', v'] of the demonstrations."""
    return [d[list(car2d.STATE_NAMES)].to_numpy(dtype=float) for d in demos]


def infer_dag_rewards(demos, Z, graph: PerformanceGraph, seed: int = 0, hidden: tuple = REWARD_HIDDEN,
                      **fit_kwargs) -> LfDSTLRewards:
    """LfD-STL rewards for one DAG: `rewards.lfdstl_continuous` over the (L, 8) demo states,
    scaled by the env's state bounds, with an MLP of ``hidden`` widths."""
    return lfdstl_continuous(graph, Z, demo_state_arrays(demos), car2d.STATE_LOW, car2d.STATE_HIGH,
                             hidden=tuple(hidden), seed=seed, **fit_kwargs)


def map_states(nx: int = 121, ny: int = 101, fixed=MAP_FIXED) -> tuple[np.ndarray, tuple]:
    """States on an (ny, nx) grid over the workspace, other dims at ``fixed``; and the extent."""
    x0, x1, y0, y1 = car2d.WORKSPACE
    X, Y = np.meshgrid(np.linspace(x0, x1, nx), np.linspace(y0, y1, ny))
    S = np.empty((X.size, len(car2d.STATE_NAMES)), dtype=np.float32)
    S[:, 0], S[:, 1] = X.ravel(), Y.ravel()
    for k, name in enumerate(car2d.STATE_NAMES[2:], start=2):
        S[:, k] = fixed[name]
    return S, (x0, x1, y0, y1)


def reward_map(model, nx: int = 121, ny: int = 101, fixed=MAP_FIXED) -> tuple[np.ndarray, tuple]:
    """The learned reward over (x, y), shape (ny, nx) (rows = y), and its extent."""
    S, extent = map_states(nx, ny, fixed)
    return model(S).reshape(ny, nx), extent


def rank_correlation(a, b) -> float:
    """Spearman rank correlation of two equally shaped reward maps (all cells)."""
    from scipy.stats import spearmanr

    a, b = np.ravel(a), np.ravel(b)
    if a.shape != b.shape:
        raise ValueError(f"maps differ in size: {a.size} vs {b.size}")
    return float(spearmanr(a, b).statistic)


def learned_env(reward_fn, reward_range: tuple[float, float], seed: int = 0, gamma: float = PPO_KWARGS["gamma"],
                n_envs: int = N_ENVS):
    """``n_envs`` copies of `Car2DEnv` paying the learned reward under the terminal-state rule of
    `peg_utils.rl.sb3.LearnedRewardVecEnv` at ``gamma``, PPO's (``reward_range``: the demonstrated states')."""
    from peg_utils.rl.sb3 import learned_reward_env

    return learned_reward_env(car2d.Car2DEnv, reward_fn, gamma, reward_range, n_envs=n_envs, seed=seed)


def rollout(policy, seed: int) -> pd.DataFrame:
    """One deterministic episode of ``policy`` in `Car2DEnv` (reset with ``seed``): the states visited.

    The frame's ``attrs["event"]`` is the final event ("goal", "collision", "left_workspace" or "horizon").
    """
    env = car2d.Car2DEnv()
    obs, _ = env.reset(seed=seed)
    states, done, info = [obs], False, {}
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs, deterministic=True)[0])
        states.append(obs)
        done = terminated or truncated
    frame = pd.DataFrame(np.array(states), columns=list(car2d.STATE_NAMES))
    frame.attrs["event"] = info.get("event") or "horizon"
    return frame


def draw_demos(ax, demos, lw: float = 1.2, legend: bool = False):
    """Overlay demonstration paths: good solid green shades, bad dashed red."""
    good = [d for d in demos if d.attrs["label"] == "good"]
    shades = iter(np.linspace(0.35, 0.85, max(len(good), 1)))
    for d in demos:
        bad = d.attrs["label"] == "bad"
        color = "crimson" if bad else (0.1, next(shades), 0.3)
        ax.plot(d["x"], d["y"], ls="--" if bad else "-", color=color, lw=lw, label=d.attrs["name"])
    if legend:
        ax.legend(fontsize=6, loc="upper right", ncol=2)
    return ax
