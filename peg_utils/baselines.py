"""Baselines of the paper's comparisons.

Orderings for the user study (Sec. 4.3): K-means + linear SVM on the cluster labels, uniform
random priority assignments, and the normalised Hamming distance that scores them.

Tabular inverse reinforcement learning (Sec. 4.1, App. "Discrete-World"): maximum entropy IRL
(Ziebart et al., AAAI 2008) and maximum causal entropy IRL (Ziebart et al., ICML 2010), both with
one-hot state features (the reward is one free parameter per state, ``R = theta``), the exact
transitions ``P[s, a, s']`` and a finite horizon. Both treat every demonstration as expert
behaviour -- they have no notion of a demonstration's quality.

Model: trajectories start in ``start`` and run for ``T = horizon + 1`` states unless they enter a
terminal cell, which ends them (as it ends the environment's episodes; its reward is counted once).
Soft value iteration with discount gamma (``discount``; 1 is Ziebart's undiscounted form), backwards
from ``V_{T-1} = R``::

    Q_t(s, a) = R(s) + gamma * agg_{s' ~ P(.|s, a)} V_{t+1}(s'),   V_t(s) = logsumexp_a Q_t(s, a),
    V_t(s) = R(s) for terminal s,   pi_t(a | s) = exp(Q_t(s, a) - V_t(s)).

MCE IRL uses the expectation ``agg = E_{s'}[V(s')]`` (soft Bellman equation of Ziebart 2010);
MaxEnt IRL uses the state-partition recursion of Ziebart 2008 (Alg. 1, backward pass),
``agg = log E_{s'}[exp V(s')]``, which is optimistic about the transitions. A forward pass gives the
expected (discounted) state visitations ``D = sum_t gamma^t D_t`` with ``D_{t+1}(s') = sum_{s
non-terminal, a} D_t(s) pi_t(a|s) P(s'|s, a)`` (Alg. 1, forward pass).

Fit: both look for theta where the demonstrations' visit counts mu_demo (same discount) match D, up to
an L2 penalty (a Gaussian prior on each cell's reward): ``F(theta) = mu_demo - D(theta) - l2 theta = 0``.
For MCE, F is the exact gradient of the per-demonstration log-likelihood ``theta . mu_demo - V_0(start)``
minus ``l2 ||theta||^2 / 2``, maximised by L-BFGS. For MaxEnt, Alg. 1's forward
pass uses P itself, which under stochastic dynamics is not the gradient of any objective (the path
distribution the backward pass normalises reweights the successors by exp V), so F = 0 is solved as a
root-finding problem by DF-SANE (Barzilai-Borwein steps along F with a non-monotone line search on
|F|, i.e. the usual gradient-ascent update with an adaptive step). Without the penalty a solution
rarely exists here: with slips, a handful of demonstrations visits cells in proportions no policy
reproduces (a slip seen 1 time in 1), so theta diverges and feature matching is never reached. The
penalty makes the solution finite (and gives MaxEnt's F a zero where it had none); `IRLResult`
reports the feature-matching gap left at it and whether max |F| reached the tolerance.
Demonstrations that stop early at a non-terminal cell (a user giving up) have no counterpart in the
model, which adds to that gap.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import product

import numpy as np
from scipy.optimize import minimize, root

from .peglearn import rank_levels
from .rl.tabular import sampling_tables

IRL_METHODS = ("maxent", "mce")
#: Weight of the penalty ``||theta||^2 / 2`` on the per-demonstration log-likelihood (`irl`): of the two
#: penalties tried on notebook 01's fits (0.0125 and 0.05), the one at which they converge, chosen before any
#: success rate was looked at; notebook 01 flags each fit that still misses the tolerance.
L2 = 0.05


def visitation_counts(state_seqs: Sequence[Sequence[int]], n_states: int,
                      discount: float = 1.0) -> np.ndarray:
    """Empirical feature expectations of one-hot state features: mean (discounted) visits per state
    per demonstration, the visit at step t weighted ``discount ** t``."""
    seqs = [np.asarray(s, dtype=int) for s in state_seqs]
    if not seqs:
        raise ValueError("need at least one demonstration")
    for d, s in enumerate(seqs):
        if s.ndim != 1 or s.size == 0 or s.min() < 0 or s.max() >= n_states:
            raise ValueError(f"demonstration {d}: states must be a non-empty 1-D sequence in [0, {n_states})")
    weights = np.concatenate([discount ** np.arange(s.size) for s in seqs])
    return np.bincount(np.concatenate(seqs), weights=weights, minlength=n_states) / len(seqs)


@dataclass
class IRLResult:
    """Learned state rewards and how far the fit got.

    ``svf`` is the model's expected (discounted) visitation under ``rewards``; ``gap`` the L1
    feature-matching gap ``||mu_demo - svf||_1``; ``grad_max`` the largest entry of the residual F
    (module docstring) at the end, ``converged`` whether it fell below ``tol``; ``iterations`` the
    L-BFGS steps (MCE) or F evaluations (MaxEnt); ``grad_history`` max |F| at every evaluation;
    ``l2`` the penalty weight used."""

    rewards: np.ndarray
    svf: np.ndarray
    gap: float
    grad_max: float
    converged: bool
    iterations: int
    grad_history: list
    l2: float
    seconds: float


def _successors(P) -> tuple[np.ndarray, np.ndarray]:
    """``succ[s, a, k]`` and ``prob[s, a, k]`` listing the non-zero entries of P (zero-padded)."""
    succ, cum = sampling_tables(P)
    return succ, np.diff(cum, axis=2, prepend=0.0)


def _logsumexp(x, axis, b=None):
    """log(sum(b * exp(x))) along axis; the maximum is taken where b > 0 (rows of P sum to 1)."""
    top = x.max(axis=axis, keepdims=True)
    e = np.exp(x - top)
    return np.log((e if b is None else b * e).sum(axis=axis)) + top.squeeze(axis)


def _backward(rewards, succ, prob, terminal, T: int, method: str, discount: float):
    """Soft value iteration (module docstring): the policy ``pi[t, s, a]`` (t = 0..T-2) and ``V_0``."""
    V = rewards.copy()
    pis = np.empty((T - 1,) + succ.shape[:2])
    for t in range(T - 2, -1, -1):
        nxt = V[succ]
        agg = (prob * nxt).sum(axis=2) if method == "mce" else _logsumexp(nxt, 2, prob)
        Q = rewards[:, None] + discount * agg
        Vt = _logsumexp(Q, 1)
        pis[t] = np.exp(Q - Vt[:, None])
        V = np.where(terminal, rewards, Vt)
    return pis, V


def soft_policy(rewards, succ, prob, terminal, T: int, method: str = "mce",
                discount: float = 1.0) -> np.ndarray:
    """Time-varying soft-optimal policy ``pi[t, s, a]`` for t = 0..T-2 (module docstring).

    ``succ``/``prob`` list the successors of every (s, a) with their probabilities (zero-padded,
    padding repeating a real successor, as `peg_utils.rl.sampling_tables` builds them).
    """
    return _backward(rewards, succ, prob, terminal, T, method, discount)[0]


def expected_visitation(pis, succ, prob, terminal, start: int, discount: float = 1.0) -> np.ndarray:
    """Expected (discounted) visits of every state under the policy ``pi[t, s, a]``, terminal cells
    ending a run."""
    S = succ.shape[0]
    D = np.zeros(S)
    D[start] = 1.0
    total = D.copy()
    live = ~terminal
    for t, pi in enumerate(pis, start=1):
        flow = (D * live)[:, None, None] * pi[:, :, None] * prob
        D = np.bincount(succ.ravel(), weights=flow.ravel(), minlength=S)
        total += discount ** t * D
    return total


def irl(P, terminal, start: int, state_seqs, horizon: int, method: str = "mce", iterations: int = 1000,
        tol: float = 1e-4, discount: float = 1.0, l2: float = L2) -> IRLResult:
    """Tabular MaxEnt (``method="maxent"``) or MCE (``"mce"``) IRL with one-hot state features.

    Parameters
    ----------
    P : ndarray (S, A, S)
        Exact transition probabilities.
    terminal : ndarray (S,) of bool
        Cells that end a trajectory.
    start : int
        Start state of every trajectory.
    state_seqs : list of 1-D int arrays
        The demonstrations' visited states (start first).
    horizon : int
        Maximum number of steps; trajectories have at most ``horizon + 1`` states.
    method : {"maxent", "mce"}
    iterations, tol : at most ``iterations`` L-BFGS steps (MCE) or evaluations of F (MaxEnt);
        converged when every entry of F is below ``tol`` in absolute value.
    discount : float in (0, 1], default 1
        Discount of the soft Bellman backup and of the visitation counts (1 = Ziebart's
        undiscounted finite horizon; set it to the RL learner's gamma so the rewards are learned for
        the same objective they will be optimised under).
    l2 : float >= 0, default `L2`
        Weight of the penalty ``||theta||^2 / 2`` on the per-demonstration log-likelihood (a Gaussian
        prior, MAP estimate). 0 fits the plain model, whose solution does not exist when no policy
        reproduces the visit counts.

    Returns
    -------
    IRLResult
        ``rewards`` (S,) is theta.
    """
    P = np.asarray(P, dtype=float)
    if P.ndim != 3 or P.shape[0] != P.shape[2]:
        raise ValueError(f"P must be (S, A, S), got shape {P.shape}")
    longest = max((len(s) for s in state_seqs), default=0)
    if longest > horizon + 1:
        raise ValueError(f"a demonstration has {longest} states, more than horizon + 1 = {horizon + 1}")
    mu = visitation_counts(state_seqs, P.shape[0], discount)
    return irl_from_visitation(P, terminal, start, mu, horizon, method, iterations, tol, discount, l2)


def irl_from_visitation(P, terminal, start: int, mu, horizon: int, method: str = "mce",
                        iterations: int = 1000, tol: float = 1e-4, discount: float = 1.0,
                        l2: float = L2) -> IRLResult:
    """`irl` given the demonstrations' feature expectations ``mu`` (S,) instead of their states."""
    if method not in IRL_METHODS:
        raise ValueError(f"method must be one of {IRL_METHODS}, got {method!r}")
    P = np.asarray(P, dtype=float)
    S = P.shape[0]
    terminal = np.asarray(terminal, dtype=bool)
    mu = np.asarray(mu, dtype=float)
    if terminal.shape != (S,) or mu.shape != (S,) or not 0 <= int(start) < S:
        raise ValueError(f"terminal and mu must be ({S},) and start in [0, {S})")
    if horizon < 1 or iterations < 1 or not tol > 0 or not 0 < discount <= 1 or not l2 >= 0:
        raise ValueError(f"need horizon >= 1, iterations >= 1, tol > 0, 0 < discount <= 1, l2 >= 0; got "
                         f"{horizon}, {iterations}, {tol}, {discount}, {l2}")
    succ, prob = _successors(P)
    start, T, t0 = int(start), horizon + 1, time.perf_counter()
    history = []

    def solve(theta):
        """The soft value V_0(start) and the residual F(theta) = mu - D(theta) - l2 theta."""
        pis, V = _backward(theta, succ, prob, terminal, T, method, discount)
        F = mu - expected_visitation(pis, succ, prob, terminal, start, discount) - l2 * theta
        history.append(float(np.abs(F).max()))
        return V[start], F

    if method == "mce":  # maximise theta . mu - V_0 - l2 |theta|^2 / 2, whose gradient is F
        def loss(theta):
            v, F = solve(theta)
            return v - theta @ mu + 0.5 * l2 * theta @ theta, -F
        fit = minimize(loss, np.zeros(S), jac=True, method="L-BFGS-B",
                       options={"maxiter": iterations, "gtol": tol / 10, "ftol": 1e-15, "maxcor": 20})
        steps = int(fit.nit)
    else:  # no objective: solve F = 0
        fit = root(lambda theta: solve(theta)[1], np.zeros(S), method="df-sane",
                   options={"fatol": tol / 10, "ftol": 0.0, "maxfev": iterations, "fnorm": lambda F: np.abs(F).max()})
        steps = int(fit.nfev)
    theta = fit.x
    _, F = solve(theta)
    grad_max = float(np.abs(F).max())
    gap = float(np.abs(F + l2 * theta).sum())  # ||mu - D||_1
    return IRLResult(theta, mu - F - l2 * theta, gap, grad_max, grad_max < tol, steps, history[:-1], l2,
                     time.perf_counter() - t0)


def maxent_irl(P, terminal, start, state_seqs, horizon, **kwargs) -> IRLResult:
    """Maximum entropy IRL (Ziebart et al. 2008); see `irl`."""
    return irl(P, terminal, start, state_seqs, horizon, method="maxent", **kwargs)


def mce_irl(P, terminal, start, state_seqs, horizon, **kwargs) -> IRLResult:
    """Maximum causal entropy IRL (Ziebart et al. 2010); see `irl`."""
    return irl(P, terminal, start, state_seqs, horizon, method="mce", **kwargs)


# --- orderings of the user study (Sec. 4.3) ---

def all_assignments(n_specs: int = 3, n_levels: int = 3) -> np.ndarray:
    """Every assignment of a level 1..n_levels to each spec: (n_levels ** n_specs, n_specs)."""
    return np.array(list(product(range(1, n_levels + 1), repeat=n_specs)), dtype=int)


def random_levels(n: int, rng: np.random.Generator, n_specs: int = 3, n_levels: int = 3) -> np.ndarray:
    """``n`` orderings drawn uniformly from the ``n_levels ** n_specs`` assignments (27 for 3 x 3)."""
    return rng.integers(1, n_levels + 1, (int(n), n_specs))


def hamming(a, b) -> np.ndarray:
    """Normalised Hamming distance along the last axis: the fraction of specs whose levels differ."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape[-1] != b.shape[-1]:
        raise ValueError(f"orderings must have equal length, got {a.shape[-1]} and {b.shape[-1]}")
    return (a != b).mean(axis=-1)


def kmeans_inertia(Z, k_max: int | None = None, seed: int = 0) -> np.ndarray:
    """K-means inertia for k = 1..k_max (default: m - 1, at most 6), n_init = 10."""
    from sklearn.cluster import KMeans  # imported here: scikit-learn takes seconds to import, and only Km+SVM uses it
    Z = np.asarray(Z, dtype=float)
    k_max = min(Z.shape[0] - 1, 6) if k_max is None else int(k_max)
    if not 1 <= k_max < Z.shape[0]:
        raise ValueError(f"k_max must be in 1..{Z.shape[0] - 1} for {Z.shape[0]} demonstrations, got {k_max}")
    return np.array([KMeans(k, n_init=10, random_state=seed).fit(Z).inertia_ for k in range(1, k_max + 1)])


def elbow(inertia) -> int:
    """The elbow of an inertia curve (index 0 = k 1): the k with the largest second difference."""
    inertia = np.asarray(inertia, dtype=float)
    if inertia.size < 3:
        raise ValueError(f"the elbow needs inertia for at least k = 1..3, got {inertia.size} values")
    return int(np.argmax(inertia[:-2] - 2 * inertia[1:-1] + inertia[2:]) + 2)


def kmeans_svm_levels(Z, k: int | None = None, C: float = 1.0, seed: int = 0) -> tuple[np.ndarray, dict]:
    """Km+SVM ordering (Sec. 4.3): cluster the demos, fit a linear SVM to the labels, rank |coef|.

    Parameters
    ----------
    Z : array-like (m, n)
        Normalised scores of one batch's demonstrations.
    k : int, optional
        Number of clusters; by default the `elbow` of `kmeans_inertia` (k_max = min(m - 1, 6,
        number of distinct rows)).
    C : float, default 1
        SVM regularisation (scikit-learn's default; the paper gives none).

    Returns
    -------
    levels : ndarray (n,) of int
        3 for the largest |coef| (summed over the one-vs-one classifiers when k > 2), ties share.
    info : dict
        ``k``, ``inertia`` (k = 1.., or None when k was given), ``labels``, ``coef`` (n,).
    """
    from sklearn.cluster import KMeans
    from sklearn.svm import SVC

    Z = np.asarray(Z, dtype=float)
    if Z.ndim != 2 or Z.shape[0] < 3 or not np.isfinite(Z).all():
        raise ValueError(f"Z must be a finite (m >= 3, n) matrix, got shape {Z.shape}")
    distinct = len(np.unique(Z, axis=0))
    if distinct < 2:
        raise ValueError("all demonstrations have identical scores: a single cluster, no SVM can be fitted")
    inertia = kmeans_inertia(Z, k_max=min(Z.shape[0] - 1, 6, distinct), seed=seed) if k is None else None
    if k is None:
        k = elbow(inertia) if inertia.size >= 3 else 2   # with 2 distinct rows only k = 2 is possible
    k = int(k)
    if not 2 <= k <= distinct:
        raise ValueError(f"k must be in 2..{distinct} (the number of distinct demonstrations), got {k}")
    labels = KMeans(k, n_init=10, random_state=seed).fit_predict(Z)
    coef = np.abs(SVC(kernel="linear", C=C).fit(Z, labels).coef_).sum(axis=0)
    return rank_levels(coef), {"k": k, "inertia": inertia, "labels": labels, "coef": coef}
