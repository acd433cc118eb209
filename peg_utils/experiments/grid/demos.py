"""Grid-world demonstrations: scripted demonstrators, their STL scores, save/load (App. "Discrete-World").

The paper's users clicked, in a PyGame GUI, on the neighbouring cell they wanted next, towards the
goal; slips (unknown to them) sometimes moved them elsewhere, and they went on clicking from there
until they reached the goal or quit. Our scripted demonstrators do the same: at every step they
click a neighbour on a shortest obstacle-free path (BFS) from the current cell, re-planning after
each slip. They differ in care (see `DEMONSTRATORS`): careful ones prefer the shortest-path move
farthest from obstacles, hurried ones the move that hugs obstacles (cutting corners next to them),
careless ones also hug and sometimes click a random neighbour, and the impatient one gives up after
its second slip. Every demonstration also ends at a terminal cell or at the env horizon.

Specifications (App. "Discrete-World", Manhattan distances, dt = 1 step):
phi1 = G(d_obs >= 1) (avoid obstacles), phi2 = F(d_goal < 1) (reach the goal) and
phi3 = F_[0, T_goal](d_goal < 1) (reach it within the BFS time T_goal; the paper writes
F(t <= T_goal), whose robustness is the constant T_goal on every trace, so the deadline is put on the
operator). All three robustness values are in cells.

Files: ``data/demos/grid/grid{N}_p{p}.npz`` (schema in ``data/demos/grid/README.md``). Command line::

    python -m peg_utils.demos grid [--force]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from peg_utils.experiments.shared import MANIFEST, record_files, verify_files
from peg_utils.io import ROOT, refuse_overwrite, staged_folder
from peg_utils.stl import Spec, score_matrix

from .env import N_ACTIONS, GridWorldEnv, bfs_distances

DATA_DIR = ROOT / "data" / "demos" / "grid"
REGENERATE = "python -m peg_utils.demos grid --force"
SPEC_NAMES = ("phi1", "phi2", "phi3")
#: Layouts: one obstacle density for every size; layout k is drawn from seed k (k = 0..LAYOUTS-1).
#: Layout 0 carries every slip probability; the others are recorded at P_MAIN only.
DENSITY, LAYOUTS = 0.10, 5
SIZES, SLIPS, P_MAIN = (5, 8, 15), (0.1, 0.2, 0.4, 0.6, 0.8), 0.2
#: Demonstrations per grid (the paper's m = 8) and how many rounds of the roster are recorded for
#: the IRL sample-size study (16 rounds = 16x as many demonstrations; the first round is the m = 8 set).
DEMOS_PER_GRID, ROUNDS_MAIN = 8, 16


@dataclass(frozen=True)
class Demonstrator:
    """A scripted user. ``clearance`` +1 prefers moves far from obstacles, -1 hugs them;
    ``misclick`` is the probability of clicking a random neighbour; ``max_slips`` (if set) is the
    number of slips after which the user gives up."""

    name: str
    clearance: int
    misclick: float = 0.0
    max_slips: int | None = None


DEMONSTRATORS = (
    Demonstrator("careful", +1),
    Demonstrator("careful", +1),
    Demonstrator("careful", +1),
    Demonstrator("hurried", -1),
    Demonstrator("hurried", -1),
    Demonstrator("careless", -1, misclick=0.15),
    Demonstrator("careless", -1, misclick=0.15),
    Demonstrator("impatient", +1, max_slips=2),
)


def grid_specs(T_goal: int) -> list[Spec]:
    """phi1, phi2, phi3 of the grid world for a shortest-path time ``T_goal`` (module docstring)."""
    return [
        Spec("phi1", "always(d_obs >= 1.0)", ("d_obs",), "avoid obstacles at all times (hard)"),
        Spec("phi2", "eventually(d_goal < 1.0)", ("d_goal",), "eventually reach the goal"),
        Spec("phi3", f"eventually[0:{int(T_goal)}](d_goal < 1.0)", ("d_goal",),
             f"reach the goal within T_goal = {int(T_goal)} steps"),
    ]


def trace(env: GridWorldEnv, states) -> dict:
    """STL signals of a state sequence: Manhattan distances to the nearest obstacle and to the goal."""
    states = np.asarray(states, dtype=int)
    return {"d_obs": env.d_obs[states], "d_goal": env.d_goal[states]}


def scores(env: GridWorldEnv, demos, T_goal: int | None = None) -> pd.DataFrame:
    """Raw robustness matrix Z (rows = demonstrations, columns = phi1..phi3) via rtamt; phi3's deadline
    is ``T_goal`` (default the env's BFS time)."""
    return score_matrix(grid_specs(env.T_goal if T_goal is None else T_goal), [trace(env, s) for s in demos])


def demonstrate(env: GridWorldEnv, who: Demonstrator,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """One demonstration by ``who``: visited states (start first) and the clicked actions."""
    free = ~env.obstacle_mask.reshape(env.size, env.size)
    to_goal = bfs_distances(free, env.cell(env.goal)).ravel()
    s, slips, states, actions = env.start, 0, [env.start], []
    for _ in range(env.horizon):
        if who.max_slips is not None and slips >= who.max_slips:
            break  # gives up
        targets = env.moves[s]
        progress = np.flatnonzero((to_goal[targets] == to_goal[s] - 1) & free.ravel()[targets])
        if progress.size == 0:
            break  # cut off from the goal: nothing left to click
        if rng.random() < who.misclick:
            a = int(rng.integers(N_ACTIONS))
        else:
            pref = who.clearance * env.d_obs[targets[progress]]
            best = progress[pref == pref.max()]
            a = int(rng.choice(best))
        move = a
        if rng.random() < env.p:
            move = int(rng.choice([b for b in range(N_ACTIONS) if b != a]))
            slips += 1
        s = int(env.moves[s, move])
        states.append(s)
        actions.append(a)
        if env.terminal[s]:
            break
    return np.array(states, dtype=np.int16), np.array(actions, dtype=np.int8)


@dataclass
class GridDemos:
    """Demonstrations of one grid: the env, per-demo states/actions, who made them, raw robustness Z."""

    env: GridWorldEnv
    states: list
    actions: list
    demonstrators: list
    Z: pd.DataFrame

    def first(self, m: int) -> GridDemos:
        """The first m demonstrations (``DEMOS_PER_GRID`` is the paper's set; 4x and 16x follow)."""
        if not 1 <= m <= len(self.states):
            raise ValueError(f"m must be in [1, {len(self.states)}], got {m}")
        return GridDemos(self.env, self.states[:m], self.actions[:m], self.demonstrators[:m], self.Z.iloc[:m])

    @property
    def success(self) -> np.ndarray:
        """Whether each demonstration ended at the goal."""
        return np.array([s[-1] == self.env.goal for s in self.states])


def generate(size: int, p: float, rounds: int = 1, seed: int = 0, layout: int = 0) -> GridDemos:
    """Record ``rounds`` passes of the `DEMONSTRATORS` roster on layout ``layout`` of the (size, p)
    grid, seeded (layout 0 keeps the seeds it had before layouts were numbered)."""
    env = GridWorldEnv(size, p, seed=layout, density=DENSITY)
    roster = list(DEMONSTRATORS) * rounds
    entropy = [seed, size, int(round(p * 100))] + ([layout] if layout else [])
    seeds = np.random.SeedSequence(entropy).spawn(len(roster))
    runs = [demonstrate(env, who, np.random.default_rng(sq)) for who, sq in zip(roster, seeds)]
    states, actions = [r[0] for r in runs], [r[1] for r in runs]
    return GridDemos(env, states, actions, [w.name for w in roster], scores(env, states))


def path(size: int, p: float, root: Path | None = None, layout: int = 0) -> Path:
    """File of the (size, p) demonstrations on layout ``layout`` (layout 0 has no suffix)."""
    suffix = f"_layout{layout}" if layout else ""
    return Path(root or DATA_DIR) / f"grid{size}_p{p:.1f}{suffix}.npz"


def save(demos: GridDemos, file: Path, force: bool = False) -> Path:
    """Write demonstrations to ``file`` (npz) and its manifest entry, together (a failed write leaves
    both as they were); refuses to overwrite unless ``force``."""
    file = Path(file)
    refuse_overwrite([file], force, "pass --force (force=True) to overwrite it")
    with staged_folder(file.parent) as stage:
        _keep_manifest(file.parent, stage)
        _write(demos, stage / file.name)
        record_files(stage, {file.name: f"{len(demos.states)} demos"})
    return file


def _keep_manifest(folder: Path, stage: Path) -> None:
    """Start the staged manifest from the folder's, so the entries of the other files are kept."""
    if (folder / MANIFEST).exists():
        shutil.copyfile(folder / MANIFEST, stage / MANIFEST)


def _write(demos: GridDemos, file: Path) -> None:
    env = demos.env
    offsets = np.cumsum([0] + [len(s) for s in demos.states])
    np.savez_compressed(
        file, size=env.size, p=env.p, layout_seed=env.layout_seed, horizon=env.horizon, T_goal=env.T_goal,
        obstacles=env.obstacles.astype(np.int16), states=np.concatenate(demos.states),
        actions=np.concatenate(demos.actions), offsets=offsets, demonstrator=np.array(demos.demonstrators),
        Z=demos.Z.to_numpy(), spec_names=np.array(SPEC_NAMES),
        spec_formulas=np.array([s.formula for s in grid_specs(env.T_goal)]))


def load(size: int, p: float, root: Path | None = None, layout: int = 0) -> GridDemos:
    """Read the (size, p, layout) demonstrations written by `main` (rebuilding the env from its layout)."""
    file = path(size, p, root, layout)
    if not file.exists():
        raise FileNotFoundError(f"{file} is missing; run `python -m peg_utils.demos grid`")
    verify_files(file.parent, [file.name], REGENERATE)
    with np.load(file) as f:
        env = GridWorldEnv(int(f["size"]), float(f["p"]), seed=int(f["layout_seed"]),
                           obstacles=f["obstacles"], horizon=int(f["horizon"]))
        # Each `f[name]` decompresses the whole array again: read each once, then cut it.
        cuts, all_states, all_actions = f["offsets"], f["states"].astype(int), f["actions"].astype(int)
        states = [all_states[a:b].copy() for a, b in zip(cuts[:-1], cuts[1:])]
        acuts = cuts - np.arange(len(cuts))
        actions = [all_actions[a:b].copy() for a, b in zip(acuts[:-1], acuts[1:])]
        Z = pd.DataFrame(f["Z"], columns=[str(c) for c in f["spec_names"]])
        who = [str(w) for w in f["demonstrator"]]
    if not (len(states) == len(actions) == len(who) == len(Z)):
        raise ValueError(f"{file}: {len(states)} demonstrations but {len(Z)} score rows and {len(who)} names")
    return GridDemos(env, states, actions, who, Z)


def configs() -> list[tuple[int, float, int, int]]:
    """(size, p, rounds, layout) of every file: every size and layout at p = 0.2 with 16 rounds;
    8x8 layout 0 at the other p, 1 round."""
    main = [(n, P_MAIN, ROUNDS_MAIN, k) for n in SIZES for k in range(LAYOUTS)]
    return main + [(8, p, 1, 0) for p in SLIPS if p != P_MAIN]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m peg_utils.demos grid",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--force", action="store_true", help="overwrite existing files")
    parser.add_argument("--out", type=Path, default=DATA_DIR, help=f"output folder (default {DATA_DIR})")
    args = parser.parse_args(argv)
    todo = [(n, p, k, layout, path(n, p, args.out, layout)) for n, p, k, layout in configs()]
    try:
        refuse_overwrite([f for *_, f in todo], args.force)
    except FileExistsError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    with staged_folder(args.out) as stage:  # every file replaced together at the end, or none
        _keep_manifest(args.out, stage)
        for n, p, k, layout, file in todo:
            start = time.perf_counter()
            demos = generate(n, p, rounds=k, layout=layout)
            _write(demos, stage / file.name)
            record_files(stage, {file.name: f"{len(demos.states)} demos"})
            print(f"made {file.name} ({len(demos.states)} demos, {demos.success.mean():.0%} reach the goal, "
                  f"{time.perf_counter() - start:.1f} s)")
    print(f"wrote {len(todo)} files to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
