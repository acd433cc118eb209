"""Stochastic grid world of the discrete experiments (paper Sec. 4.1, App. "Discrete-World").

A FrozenLake-like N x N grid: the agent starts in the top-left cell and must reach the goal in
the bottom-right cell without entering an obstacle. Obstacles are placed uniformly at random from
a seed, re-drawn until breadth-first search finds a start-goal path. With probability ``p`` the
intended move is replaced by one of the three other moves, uniformly ("slip"); a move into the
border leaves the agent in place. An episode terminates on the goal or an obstacle and is
truncated after ``horizon`` steps. Cells are numbered ``s = row * N + col`` (row 0 on top);
actions are 0 left, 1 down, 2 right, 3 up (FrozenLake's order).

The exact dynamics are exposed as ``P[s, a, s']`` (terminal cells absorb), with the per-cell
Manhattan distances ``d_obs`` and ``d_goal`` used by the STL specifications and ``T_goal``, the
BFS length of a shortest safe path.
"""

from __future__ import annotations

from collections import deque

import gymnasium as gym
import numpy as np

#: Row/column offsets of the actions: left, down, right, up.
MOVES = np.array([[0, -1], [1, 0], [0, 1], [-1, 0]])
N_ACTIONS = len(MOVES)


def bfs_distances(free: np.ndarray, source: tuple[int, int]) -> np.ndarray:
    """Shortest 4-connected path lengths from ``source`` over the ``free`` cells (-1 if unreachable)."""
    n_rows, n_cols = free.shape
    dist = np.full(free.shape, -1, dtype=int)
    if not free[source]:
        return dist
    dist[source] = 0
    queue = deque([source])
    while queue:
        r, c = queue.popleft()
        for dr, dc in MOVES:
            rr, cc = r + dr, c + dc
            if 0 <= rr < n_rows and 0 <= cc < n_cols and free[rr, cc] and dist[rr, cc] < 0:
                dist[rr, cc] = dist[r, c] + 1
                queue.append((rr, cc))
    return dist


def place_obstacles(size: int, n_obstacles: int, rng: np.random.Generator,
                    start: tuple[int, int], goal: tuple[int, int], max_tries: int = 1000) -> np.ndarray:
    """Random obstacle mask with a start-goal path guaranteed by BFS (re-drawn until one exists)."""
    candidates = np.array([r * size + c for r in range(size) for c in range(size)
                           if (r, c) not in (start, goal)])
    if not 0 <= n_obstacles <= candidates.size:
        raise ValueError(f"n_obstacles must be in [0, {candidates.size}] for a {size}x{size} grid, "
                         f"got {n_obstacles}")
    for _ in range(max_tries):
        mask = np.zeros(size * size, dtype=bool)
        mask[rng.choice(candidates, size=n_obstacles, replace=False)] = True
        mask = mask.reshape(size, size)
        if bfs_distances(~mask, start)[goal] > 0:
            return mask
    raise ValueError(f"no layout with a start-goal path in {max_tries} draws of {n_obstacles} obstacles")


def manhattan_to(cells: np.ndarray, size: int) -> np.ndarray:
    """Manhattan distance of every cell of a size x size grid to the nearest of ``cells`` ((k, 2))."""
    rows, cols = np.divmod(np.arange(size * size), size)
    if len(cells) == 0:
        return np.full(size * size, 2.0 * size)
    d = np.abs(rows[:, None] - cells[None, :, 0]) + np.abs(cols[:, None] - cells[None, :, 1])
    return d.min(axis=1).astype(float)


class GridWorldEnv(gym.Env):
    """Slippery N x N grid with random obstacles (gymnasium, Discrete observations and actions).

    Parameters
    ----------
    size : int, >= 2
        Grid side N.
    p : float in [0, 1)
        Slip probability: the intended move is replaced by a uniformly random other move.
    seed : int, default=0
        Seeds the obstacle layout (not the episodes: pass ``seed`` to `reset` for those).
    density : float, default=0.15
        Fraction of the N^2 cells that are obstacles (rounded), ignored if ``obstacles`` is given.
    obstacles : array-like of (row, col), optional
        Explicit obstacle cells (e.g. to rebuild a saved layout).
    horizon : int, optional
        Steps before truncation; default N^2.

    Attributes
    ----------
    P : ndarray (S, A, S)
        Exact transition probabilities; terminal cells are absorbing.
    terminal, obstacle_mask : ndarray (S,) of bool
    start, goal : int
        Start and goal cell indices.
    d_obs, d_goal : ndarray (S,)
        Manhattan distance of each cell to the nearest obstacle and to the goal.
    T_goal : int
        BFS length of a shortest obstacle-free start-goal path.
    """

    metadata = {"render_modes": ["ansi"]}

    def __init__(self, size: int, p: float, seed: int = 0, density: float = 0.15, obstacles=None,
                 horizon: int | None = None):
        if not isinstance(size, int | np.integer) or size < 2:
            raise ValueError(f"size must be an integer >= 2, got {size!r}")
        if not 0.0 <= float(p) < 1.0:
            raise ValueError(f"slip probability p must be in [0, 1), got {p!r}")
        self.size, self.p = int(size), float(p)
        self.horizon = self.size ** 2 if horizon is None else int(horizon)
        if self.horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {horizon!r}")
        start_rc, goal_rc = (0, 0), (self.size - 1, self.size - 1)
        if obstacles is None:
            if not 0.0 <= density < 1.0:
                raise ValueError(f"density must be in [0, 1), got {density!r}")
            n_obs = int(round(density * self.size ** 2))
            mask = place_obstacles(self.size, n_obs, np.random.default_rng(seed), start_rc, goal_rc)
        else:
            cells = np.asarray(obstacles, dtype=int).reshape(-1, 2)
            if ((cells < 0) | (cells >= self.size)).any():
                raise ValueError(f"obstacle cells must lie in the {self.size}x{self.size} grid")
            mask = np.zeros((self.size, self.size), dtype=bool)
            mask[cells[:, 0], cells[:, 1]] = True
            if mask[start_rc] or mask[goal_rc]:
                raise ValueError("the start and goal cells cannot be obstacles")
        bfs = bfs_distances(~mask, start_rc)
        if bfs[goal_rc] < 0:
            raise ValueError("the obstacles block every path from start to goal")
        self.layout_seed = int(seed)
        self.T_goal = int(bfs[goal_rc])
        self.n_states = self.size ** 2
        self.start, self.goal = 0, self.n_states - 1
        self.obstacle_mask = mask.ravel()
        self.obstacles = np.argwhere(mask)
        self.terminal = self.obstacle_mask.copy()
        self.terminal[self.goal] = True
        self.d_obs = manhattan_to(self.obstacles, self.size)
        self.d_goal = manhattan_to(np.array([goal_rc]), self.size)
        self.moves = self._move_table()
        self.P = self._transitions()
        self.observation_space = gym.spaces.Discrete(self.n_states)
        self.action_space = gym.spaces.Discrete(N_ACTIONS)
        self.state, self.t = self.start, 0

    def _move_table(self) -> np.ndarray:
        """``moves[s, a]``: the cell reached from s by move a without slipping (border: stay)."""
        rows, cols = np.divmod(np.arange(self.n_states), self.size)
        r = np.clip(rows[:, None] + MOVES[None, :, 0], 0, self.size - 1)
        c = np.clip(cols[:, None] + MOVES[None, :, 1], 0, self.size - 1)
        return r * self.size + c

    def _transitions(self) -> np.ndarray:
        S, A = self.n_states, N_ACTIONS
        # probability that action a executes move b: 1 - p on the diagonal, p / 3 elsewhere
        execute = np.full((A, A), self.p / (A - 1))
        np.fill_diagonal(execute, 1.0 - self.p)
        P = np.zeros((S, A, S))
        for b in range(A):
            np.add.at(P, (np.arange(S)[:, None], np.arange(A)[None, :], self.moves[:, b][:, None]),
                      execute[None, :, b])
        ends = self.terminal.nonzero()[0]
        P[ends] = 0.0
        P[ends, :, ends] = 1.0  # absorbing: P[s, a, s] = 1 for every action
        return P

    def cell(self, s: int) -> tuple[int, int]:
        """(row, col) of cell index s."""
        return divmod(int(s), self.size)

    def reset(self, *, seed: int | None = None, options=None):
        super().reset(seed=seed)
        self.state, self.t = self.start, 0
        return self.state, {}

    def step(self, action):
        if not self.action_space.contains(int(action)):
            raise ValueError(f"action must be in 0..{N_ACTIONS - 1}, got {action!r}")
        move = int(action)
        slipped = self.p > 0 and self.np_random.random() < self.p
        if slipped:
            move = int(self.np_random.choice([b for b in range(N_ACTIONS) if b != move]))
        self.state = int(self.moves[self.state, move])
        self.t += 1
        at_goal = self.state == self.goal
        terminated = bool(self.terminal[self.state])
        truncated = not terminated and self.t >= self.horizon
        info = {"slipped": bool(slipped), "move": move, "is_success": at_goal}
        return self.state, float(at_goal), terminated, truncated, info

    def render(self):
        """Text map: S start, G goal, X obstacle, A agent, . free."""
        chars = np.full(self.n_states, ".")
        chars[self.obstacle_mask] = "X"
        chars[self.start], chars[self.goal] = "S", "G"
        chars[self.state] = "A"
        return "\n".join("".join(row) for row in chars.reshape(self.size, self.size))

    def layout(self) -> dict:
        """JSON-ready description that rebuilds this env via ``GridWorldEnv(**layout)``."""
        return {"size": self.size, "p": self.p, "seed": self.layout_seed,
                "obstacles": self.obstacles.tolist(), "horizon": self.horizon}
