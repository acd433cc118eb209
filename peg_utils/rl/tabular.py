"""Tabular Double Q-learning with LfD-STL's two changes, and success-rate evaluation (App. "Discrete-World").

The paper trains the grid-world policies with Double Q-learning (van Hasselt 2010), gamma = 0.8,
alpha = 0.1, decaying epsilon-greedy exploration, "with the modifications to the algorithm at 2 steps
(reward update and termination) as described by" LfD-STL (Puranic et al., CoRL 2020). That text is
not available to us; this module implements the following reconstruction and uses it unchanged for
every reward function (PeGLearn DAG, user DAG, MaxEnt IRL, MCE IRL):

1. Reward update -- a state's reward is paid once per episode. The inferred rewards are state
   rewards that grow along good demonstrations (``peg_utils.rewards``); paid on every entry they
   would make circling among high-reward cells worth more than going on (with gamma = 0.8 a
   two-cell loop of reward r is worth ~5 r). So the reward of a transition into s' is ``R[s']`` on
   the first entry into s' in the episode and 0 on re-entries (the episode's copy of the table is
   consumed as it is collected; the start cell counts as collected).
2. Termination -- the episode ends when the agent's own trajectory decides a specification: it
   satisfies the reach specification (enters a ``goal`` cell, phi2) or violates the hard one (enters
   an ``unsafe`` cell, phi1 = G(d_obs >= 1)). Neither step bootstraps. With ``M = max |R|``, a
   violation pays ``-M`` once, and the goal absorbs: the completed task keeps paying M, so its
   target is ``M / (1 - gamma)``. Without this, an obstacle no demonstration visited is worth 0
   (more than a run of slightly negative cells), and cells next to the goal, whose reward is a mean
   over fewer (better) demonstrations, can out-reward the goal. (An absorbing penalty
   ``-M / (1 - gamma)`` made the agent run out the clock in safe cells rather than risk a slip.)
   Reaching the horizon also ends the episode, but that target bootstraps as usual (a time limit
   is not a property of the state).

These two rules were chosen among variants by the success they gave with the *user* DAG's rewards
(notebook 01, section 4). Change 2 hands the learner the goal and obstacle cells (from the
specifications), so every method profits from it; notebook 01 runs a goal-only control.

Everything else is textbook Double Q-learning: with probability 1/2 table A is updated towards
``r + gamma * B[s', argmax_a A[s', a]]`` (A, B = Q1, Q2 or Q2, Q1); actions are epsilon-greedy on
``Q1 + Q2``; epsilon decays geometrically from ``eps_start`` to ``eps_end`` over ``decay_frac`` of the
episodes. Tables start at tiny seeded noise (< 1e-6) so greedy ties break at random.
"""

from __future__ import annotations

import time
from bisect import bisect_right
from dataclasses import dataclass

import numpy as np


def _check_mdp(P, start: int, terminal) -> tuple[np.ndarray, np.ndarray]:
    P = np.asarray(P, dtype=float)
    if P.ndim != 3 or P.shape[0] != P.shape[2] or P.shape[1] < 1:
        raise ValueError(f"P must be (S, A, S), got shape {P.shape}")
    if (P < 0).any() or not np.allclose(P.sum(axis=2), 1.0):
        raise ValueError("every row P[s, a, :] must be a probability distribution")
    terminal = np.asarray(terminal, dtype=bool)
    if terminal.shape != (P.shape[0],):
        raise ValueError(f"terminal must be a boolean mask of shape ({P.shape[0]},), got {terminal.shape}")
    if not 0 <= int(start) < P.shape[0]:
        raise ValueError(f"start must be a state in [0, {P.shape[0]}), got {start}")
    return P, terminal


def sampling_tables(P) -> tuple[np.ndarray, np.ndarray]:
    """Next-state sampling tables of P: ``succ[s, a, k]`` and cumulative ``cum[s, a, k]``.

    K is the largest number of successors of any (s, a). For a uniform u in [0, 1) the sampled
    successor is ``succ[s, a, (cum[s, a] <= u).sum()]``; padding entries have cum = 1 (never chosen),
    and the last real entry is set to exactly 1 so rounding cannot push u past it.
    """
    P = np.asarray(P, dtype=float)
    order = np.argsort(-P, axis=2, kind="stable")
    probs = np.take_along_axis(P, order, axis=2)
    K = int((probs > 0).sum(axis=2).max())
    succ, cum = order[:, :, :K], np.cumsum(probs[:, :, :K], axis=2)
    n_real = (probs[:, :, :K] > 0).sum(axis=2)
    cum[np.arange(K)[None, None, :] >= n_real[:, :, None] - 1] = 1.0
    last_real = np.take_along_axis(succ, (n_real - 1)[:, :, None], axis=2)
    succ = np.where(np.arange(K)[None, None, :] < n_real[:, :, None], succ, last_real)
    return succ, cum


@dataclass
class DoubleQResult:
    """The two learned tables and training statistics; ``policy`` is greedy on Q1 + Q2."""

    Q1: np.ndarray
    Q2: np.ndarray
    episodes: int
    steps: int
    train_seconds: float

    @property
    def policy(self) -> np.ndarray:
        """Greedy action of every state, shape (S,)."""
        return np.argmax(self.Q1 + self.Q2, axis=1)


def epsilon_schedule(episodes: int, eps_start: float = 1.0, eps_end: float = 0.05,
                     decay_frac: float = 0.8) -> np.ndarray:
    """Geometric decay from eps_start to eps_end over the first ``decay_frac`` of the episodes."""
    if not 0 < eps_end <= eps_start <= 1 or not 0 < decay_frac <= 1:
        raise ValueError(f"need 0 < eps_end <= eps_start <= 1 and 0 < decay_frac <= 1, got "
                         f"{eps_start}, {eps_end}, {decay_frac}")
    n_decay = max(1, int(decay_frac * episodes))
    rate = (eps_end / eps_start) ** (1.0 / n_decay)
    return np.maximum(eps_end, eps_start * rate ** np.arange(episodes))


def double_q_learning(P, rewards, start: int, terminal, horizon: int, episodes: int, goal=None,
                      unsafe=None, gamma: float = 0.8, alpha: float = 0.1, eps_start: float = 1.0,
                      eps_end: float = 0.05, decay_frac: float = 0.8, seed: int = 0) -> DoubleQResult:
    """Double Q-learning on a known-transition simulator with state rewards (module docstring).

    Parameters
    ----------
    P : ndarray (S, A, S)
        Transition probabilities used to simulate the environment (only sampled, never planned on).
    rewards : ndarray (S,)
        State rewards R[s'] (changes 1 and 2 of the module docstring).
    start : int
        Initial state of every episode.
    terminal : ndarray (S,) of bool
        Cells that end an episode (goal and obstacles).
    horizon : int
        Steps per episode before truncation.
    episodes : int
        Number of training episodes.
    goal, unsafe : ndarray (S,) of bool, optional
        Terminal cells that satisfy the reach specification (absorbing, pay ``max |R|`` per step) and
        that violate the hard specification (pay ``-max |R|`` once). Other terminal cells pay R.
    gamma, alpha : discount (paper: 0.8) and learning rate (paper: 0.1).
    eps_start, eps_end, decay_frac : epsilon-greedy schedule (`epsilon_schedule`).
    seed : int
        Seeds exploration, transitions and the table-choice coin.

    Returns
    -------
    DoubleQResult
    """
    P, terminal = _check_mdp(P, start, terminal)
    S, A, _ = P.shape
    R = np.asarray(rewards, dtype=float)
    if R.shape != (S,) or not np.isfinite(R).all():
        raise ValueError(f"rewards must be finite with shape ({S},), got {R.shape}")
    if episodes < 1 or horizon < 1:
        raise ValueError(f"episodes and horizon must be >= 1, got {episodes} and {horizon}")
    if not (0 <= gamma < 1 and 0 < alpha <= 1):
        raise ValueError(f"need 0 <= gamma < 1 and 0 < alpha <= 1, got {gamma}, {alpha}")
    masks = []
    for name, mask in (("goal", goal), ("unsafe", unsafe)):
        mask = np.zeros(S, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        if mask.shape != (S,) or (mask & ~terminal).any():
            raise ValueError(f"{name} must be a ({S},) boolean mask of terminal cells")
        masks.append(mask)
    goal, unsafe = masks
    rng = np.random.default_rng(seed)
    succ_arr, cum_arr = sampling_tables(P)
    succ, cum = succ_arr.tolist(), cum_arr.tolist()
    Q1, Q2 = rng.uniform(0, 1e-6, (S, A)).tolist(), rng.uniform(0, 1e-6, (S, A)).tolist()
    M = float(np.abs(R).max())
    reward = R.tolist()
    final = np.select([goal, unsafe], [M / (1.0 - gamma), -M], R).tolist()  # change 2: terminal targets
    done = terminal.tolist()
    eps_by_episode = epsilon_schedule(episodes, eps_start, eps_end, decay_frac).tolist()
    actions = range(A)
    collected = [-1] * S  # episode in which each state's reward was last collected
    steps, t0 = 0, time.perf_counter()
    for episode, eps in enumerate(eps_by_episode):
        draws = rng.random((horizon, 4)).tolist()
        s = int(start)
        collected[s] = episode
        for explore, pick, u, coin in draws:
            steps += 1
            if explore < eps:
                a = int(pick * A)
            else:
                q1, q2 = Q1[s], Q2[s]
                totals = [q1[b] + q2[b] for b in actions]
                a = totals.index(max(totals))
            s2 = succ[s][a][bisect_right(cum[s][a], u)]
            qa, qb = (Q1, Q2) if coin < 0.5 else (Q2, Q1)
            row = qa[s]
            if done[s2]:  # change 2: the episode ends, no bootstrap
                row[a] += alpha * (final[s2] - row[a])
                break
            if collected[s2] != episode:  # change 1: a state's reward is paid once per episode
                r, collected[s2] = reward[s2], episode
            else:
                r = 0.0
            nxt = qa[s2]
            best = nxt.index(max(nxt))
            row[a] += alpha * (r + gamma * qb[s2][best] - row[a])
            s = s2
    return DoubleQResult(np.array(Q1), np.array(Q2), episodes, steps, time.perf_counter() - t0)


def rollout_success(P, policy, start: int, goal: int, terminal, horizon: int, trials: int = 100,
                    seed: int = 0) -> np.ndarray:
    """Run ``trials`` episodes of a deterministic policy in parallel; True where the goal was reached.

    Success = entering ``goal`` within ``horizon`` steps (an obstacle or any other terminal cell
    first is a failure). Vectorised over trials; the loop is over time steps only.
    """
    P, terminal = _check_mdp(P, start, terminal)
    policy = np.asarray(policy, dtype=int)
    if policy.shape != (P.shape[0],) or policy.min() < 0 or policy.max() >= P.shape[1]:
        raise ValueError(f"policy must give an action in [0, {P.shape[1]}) for each of {P.shape[0]} states")
    if trials < 1:
        raise ValueError(f"trials must be >= 1, got {trials}")
    succ, cum = sampling_tables(P)
    rng = np.random.default_rng(seed)
    states = np.full(trials, int(start))
    alive = np.ones(trials, dtype=bool)
    for _ in range(horizon):
        idx = alive.nonzero()[0]
        if idx.size == 0:
            break
        s, a = states[idx], policy[states[idx]]
        k = (cum[s, a] <= rng.random(idx.size)[:, None]).sum(axis=1)
        states[idx] = succ[s, a, k]
        alive[idx] = ~terminal[states[idx]]
    return states == int(goal)


def success_rate(P, policy, start: int, goal: int, terminal, horizon: int, trials: int = 100,
                 seed: int = 0) -> float:
    """Fraction of ``trials`` seeded rollouts that reach the goal (see `rollout_success`)."""
    return float(rollout_success(P, policy, start, goal, terminal, horizon, trials, seed).mean())


def optimal_success(P, start: int, goal: int, terminal, horizon: int) -> float:
    """Largest probability of reaching ``goal`` within ``horizon`` steps (finite-horizon value iteration).

    The ceiling any policy can reach on the true dynamics; a reference for the learned policies.
    """
    P, terminal = _check_mdp(P, start, terminal)
    return float(_reach_values(P, goal, terminal, horizon)[start]) if start != goal else 1.0


def optimal_policy(P, start: int, goal: int, terminal, horizon: int, discount: float = 0.99) -> np.ndarray:
    """A greedy action per state on the probability of reaching ``goal`` within ``horizon`` steps, each
    step discounted by ``discount`` so that ties (every action that keeps the goal reachable) break
    towards reaching it sooner."""
    P, terminal = _check_mdp(P, start, terminal)
    return np.argmax(P @ _reach_values(P, goal, terminal, horizon, discount), axis=1)


def _reach_values(P, goal: int, terminal, horizon: int, discount: float = 1.0) -> np.ndarray:
    """Finite-horizon value iteration of the (discounted) probability of reaching ``goal``."""
    V = np.zeros(P.shape[0])
    V[goal] = 1.0
    for _ in range(horizon):
        V = np.where(terminal, 0.0, discount * (P @ V).max(axis=1))
        V[goal] = 1.0
    return V
