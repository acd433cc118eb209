"""LfD-STL reward inference, reconstructed (docs/design.md, section 6).

The paper hands its learned weights to LfD-STL (Puranic et al., CoRL 2020 / RA-L 2021), whose
reward rule we do not have verbatim. This module implements the simplest rule that respects the
facts the papers state, and uses it identically for the PeGLearn DAG and a user-defined DAG:

1. Demo scores (Sec. 3.1): ``r = Z w_hat`` with ``w_hat = w / sum(w)``, Z the tanh-normalised
   robustness matrix and w the eq. 2 weights of the DAG.
2. State rewards: state t (0-based) of demonstration d, of length L_d, gets ``r_d (t + 1) / L_d``.
   A good demonstration (r_d > 0) is rewarded more the further it gets along its way; a bad one
   (r_d < 0) is penalised more the closer it gets to its failure. Summed over a demonstration the
   rewards are proportional to r_d, so the ranking of demonstrations is kept.
3. Discrete domains: a cell's reward is the mean state reward over every visit of every demo;
   unvisited cells get 0 (`tabular_rewards`).
4. Continuous domains: states are scaled to [0, 1] by the domain's bounds; each state is spread
   over k = `SAMPLES_PER_STATE` samples N(s, sigma^2 I), sigma = `SAMPLE_SIGMA`, carrying that
   state's reward; an MLP (ReLU; its hidden widths are the domain's, 2 x 200 for the 2D car and
   2 x 512 for MiR as the paper's appendix states) regresses reward on state with Adam, MSE and
   early stopping on a held-out 10% (`infer_rewards`).

The pipeline, graph -> eq. 2 weights -> demo scores -> rewards, is `lfdstl_tabular` (discrete
states) and `lfdstl_continuous` (states in R^d); both return an `LfDSTLRewards`. The graph is an
argument, so the caller rewards with the graph it shows (learned or user-defined).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .peglearn import PerformanceGraph

#: Gaussian samples per demonstration state and their spread in the unit-scaled state: the values
#: the paper gives for LfD-STL's continuous reward inference (k = 20, sigma = 0.03).
SAMPLES_PER_STATE = 20
SAMPLE_SIGMA = 0.03


def demo_scores(Z, weights) -> np.ndarray:
    """Demonstration scores ``r = Z (w / sum w)`` (Sec. 3.1, LfD-STL's cumulative rating)."""
    Z = np.asarray(Z, dtype=float)
    w = np.asarray(weights, dtype=float)
    if Z.ndim != 2 or w.shape != (Z.shape[1],):
        raise ValueError(f"Z must be (m, n) and weights (n,), got {Z.shape} and {w.shape}")
    if not np.isfinite(Z).all():
        raise ValueError("Z contains NaN or inf")
    if not (np.isfinite(w).all() and (w > 0).all()):
        raise ValueError(f"weights must be positive (eq. 2 gives 1..n), got {w}")
    return Z @ (w / w.sum())


def state_rewards(lengths: Sequence[int], r) -> list[np.ndarray]:
    """Per-step rewards of each demonstration: step t of demo d gets ``r_d (t + 1) / L_d``."""
    r = np.asarray(r, dtype=float)
    if len(lengths) != r.size:
        raise ValueError(f"{len(lengths)} demonstrations but {r.size} scores")
    if any(int(L) != L or L < 1 for L in lengths):
        raise ValueError("every demonstration needs at least one state (lengths must be whole numbers "
                         f">= 1), got {list(lengths)}")
    return [rd * np.arange(1, int(L) + 1) / int(L) for L, rd in zip(lengths, r)]


def tabular_rewards(state_seqs: Sequence[Sequence[int]], r, n_states: int) -> np.ndarray:
    """Reward of each discrete state: the mean of the state rewards over all its visits (0 if none)."""
    seqs = []
    for d, s in enumerate(state_seqs):
        raw = np.asarray(s)
        if raw.dtype.kind not in "iu" and not (raw.dtype.kind == "f" and np.all(np.mod(raw, 1) == 0)):
            raise ValueError(f"demonstration {d}: states must be whole numbers (cell indices), got {raw[:5]!r}")
        seqs.append(raw.astype(int))
    for d, s in enumerate(seqs):
        if s.ndim != 1 or s.size == 0 or s.min() < 0 or s.max() >= n_states:
            raise ValueError(f"demonstration {d}: states must be a non-empty 1-D sequence in [0, {n_states})")
    per_step = state_rewards([s.size for s in seqs], r)
    states = np.concatenate(seqs)
    total = np.bincount(states, weights=np.concatenate(per_step), minlength=n_states)
    visits = np.bincount(states, minlength=n_states)
    return np.divide(total, visits, out=np.zeros(n_states), where=visits > 0)


def gaussian_samples(X, k: int = 20, sigma: float = 0.03, rng=None) -> np.ndarray:
    """k samples from N(x, sigma^2 I) for every row x of X, shape (len(X) * k, d), rows grouped per x."""
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or not isinstance(k, int | np.integer) or k < 1 or not sigma > 0:
        raise ValueError(f"need X (N, d), k >= 1 and sigma > 0; got {X.shape}, k={k}, sigma={sigma}")
    rng = np.random.default_rng(rng)
    return np.repeat(X, k, axis=0) + rng.normal(0.0, sigma, size=(X.shape[0] * k, X.shape[1]))


@dataclass
class RewardModel:
    """A trained reward regressor over raw (unscaled) states; call it on a batch (B, d) -> (B,)."""

    net: object
    low: np.ndarray
    high: np.ndarray
    epochs: int = 0
    train_seconds: float = 0.0
    val_loss: float = float("nan")
    history: list = field(default_factory=list)

    def scale(self, X) -> np.ndarray:
        """Map raw states into the unit box the model was trained in."""
        return (np.asarray(X, dtype=np.float32) - self.low) / (self.high - self.low)

    def __call__(self, X) -> np.ndarray:
        import torch

        X = np.atleast_2d(X)
        with torch.no_grad():
            out = self.net(torch.as_tensor(self.scale(X), dtype=torch.float32))
        return out.squeeze(-1).numpy().astype(float)


def fit_reward_mlp(X, y, hidden: Sequence[int] = (200, 200), seed: int = 0, lr: float = 1e-3,
                   batch_size: int = 512, max_epochs: int = 200, patience: int = 10,
                   val_frac: float = 0.1):
    """Fit an MLP (ReLU hidden layers) to y(X) with Adam + MSE, early stopping on a validation split.

    X must already be in the model's input scale. Returns ``(net, epochs, val_loss, history)``
    with the weights of the best validation epoch restored.
    """
    import torch

    X = np.asarray(X, dtype=np.float32)
    y = np.asarray(y, dtype=np.float32)
    if X.ndim != 2 or y.ndim != 1 or len(X) != len(y) or len(X) < 10:
        raise ValueError(f"need X (N, d) and y (N,) with N >= 10, got {X.shape} and {y.shape}")
    if not 0.0 < val_frac < 1.0:
        raise ValueError(f"val_frac must be in (0, 1), got {val_frac}")
    for name, value in (("batch_size", batch_size), ("max_epochs", max_epochs), ("patience", patience)):
        if int(value) != value or value < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {value}")
    y = y.reshape(-1, 1)
    if not (np.isfinite(X).all() and np.isfinite(y).all()):
        raise ValueError("X and y must be finite (no NaN or inf)")
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(X))
    n_val = max(1, int(round(val_frac * len(X))))
    val, train = order[:n_val], order[n_val:]
    layers, width = [], X.shape[1]
    for h in hidden:
        layers += [torch.nn.Linear(width, h), torch.nn.ReLU()]
        width = h
    net = torch.nn.Sequential(*layers, torch.nn.Linear(width, 1))
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    Xt, yt = torch.from_numpy(X), torch.from_numpy(y)
    best, best_state, stale, history = float("inf"), None, 0, []
    for epoch in range(1, max_epochs + 1):  # noqa: B007 - the last epoch run is returned
        net.train()
        for idx in np.array_split(rng.permutation(train), max(1, len(train) // batch_size)):
            opt.zero_grad()
            loss = torch.nn.functional.mse_loss(net(Xt[idx]), yt[idx])
            loss.backward()
            opt.step()
        net.eval()
        with torch.no_grad():
            val_loss = float(torch.nn.functional.mse_loss(net(Xt[val]), yt[val]))
        history.append(val_loss)
        if val_loss < best - 1e-7:
            best, stale = val_loss, 0
            best_state = {k: v.clone() for k, v in net.state_dict().items()}
        else:
            stale += 1
            if stale >= patience:
                break
    if best_state is None:
        raise ValueError("reward regression diverged: the validation loss was never finite (check X and y)")
    net.load_state_dict(best_state)
    net.eval()
    return net, epoch, best, history


def infer_rewards(demo_states: Sequence[np.ndarray], r, low, high, k: int = SAMPLES_PER_STATE,
                  sigma: float = SAMPLE_SIGMA,
                  hidden: Sequence[int] = (200, 200), seed: int = 0, **fit_kwargs) -> RewardModel:
    """Continuous LfD-STL reward inference (steps 2 and 4 of the module docstring).

    Parameters
    ----------
    demo_states : list of (L_i, d) arrays
        States visited by each demonstration.
    r : (m,) array
        Demonstration scores from `demo_scores`.
    low, high : (d,) arrays
        Domain bounds used to scale states into [0, 1] (sigma is in these units).
    k, sigma : Gaussian-neighbour samples per state and their spread.
    hidden : hidden layer widths of the MLP.
    seed : seeds the samples, the split and torch.

    Returns
    -------
    RewardModel
    """
    low = np.asarray(low, dtype=np.float32)
    high = np.asarray(high, dtype=np.float32)
    if low.shape != high.shape or (high <= low).any():
        raise ValueError(f"need low < high elementwise, got {low} and {high}")
    states = [np.asarray(s, dtype=float) for s in demo_states]
    if any(s.ndim != 2 or s.shape[1] != low.size for s in states):
        raise ValueError(f"every demonstration must be (L, {low.size}) states")
    start = time.perf_counter()
    model = RewardModel(net=None, low=low, high=high)
    X = model.scale(np.concatenate(states))
    y = np.concatenate(state_rewards([len(s) for s in states], r))
    Xs = gaussian_samples(X, k, sigma, rng=seed)
    ys = np.repeat(y, k)
    model.net, model.epochs, model.val_loss, model.history = fit_reward_mlp(Xs, ys, hidden, seed, **fit_kwargs)
    model.train_seconds = time.perf_counter() - start
    return model


@dataclass(frozen=True)
class LfDSTLRewards:
    """What the LfD-STL pipeline produced for one graph.

    Attributes
    ----------
    graph : PerformanceGraph
        The graph whose eq. 2 weights were used.
    weights : ndarray (n,)
        Its eq. 2 weights.
    demo_scores : ndarray (m,)
        ``r = Z w_hat`` (`demo_scores`).
    reward : ndarray (n_states,) or RewardModel
        The per-state reward table (tabular) or the fitted reward regressor (continuous).
    seconds : float
        Wall time of scores and rewards (the graph was learned before).
    """

    graph: PerformanceGraph
    weights: np.ndarray
    demo_scores: np.ndarray
    reward: np.ndarray | RewardModel
    seconds: float


def _scores_for(graph: PerformanceGraph, Z) -> tuple[np.ndarray, np.ndarray]:
    """eq. 2 weights of ``graph`` and ``r = Z w_hat``; DataFrame columns must be the graph's specs."""
    if not isinstance(graph, PerformanceGraph):
        raise ValueError(f"graph must be a PerformanceGraph, got {type(graph).__name__}")
    columns = getattr(Z, "columns", None)
    if columns is not None and tuple(str(c) for c in columns) != graph.specs:
        raise ValueError(f"Z's columns {list(columns)} are not the graph's specs {list(graph.specs)}")
    return graph.weights, demo_scores(Z, graph.weights)


def lfdstl_tabular(graph: PerformanceGraph, Z, state_seqs: Sequence[Sequence[int]],
                   n_states: int) -> LfDSTLRewards:
    """Discrete-state LfD-STL rewards (steps 1-3 of the module docstring) for ``graph``."""
    start = time.perf_counter()
    weights, r = _scores_for(graph, Z)
    table = tabular_rewards(state_seqs, r, n_states)
    return LfDSTLRewards(graph, weights, r, table, time.perf_counter() - start)


def lfdstl_continuous(graph: PerformanceGraph, Z, demo_states: Sequence[np.ndarray], low, high,
                      hidden: Sequence[int], seed: int = 0, **fit_kwargs) -> LfDSTLRewards:
    """Continuous-state LfD-STL rewards (steps 1, 2 and 4) for ``graph``: a `RewardModel`.

    ``hidden`` is the domain's MLP widths; ``fit_kwargs`` go to `fit_reward_mlp` (e.g. an epoch cap).
    """
    start = time.perf_counter()
    weights, r = _scores_for(graph, Z)
    model = infer_rewards(demo_states, r, low, high, hidden=hidden, seed=seed, **fit_kwargs)
    return LfDSTLRewards(graph, weights, r, model, time.perf_counter() - start)
