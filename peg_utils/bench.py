"""`make bench`: learn_graph against the literal Alg. 1 + Alg. 2 loop, its time/memory scaling, the
MiR env's steps/s and its PPO and TD3 training speeds (`peg_utils.experiments.mir.bench`).

Writes ``results/bench.json`` (atomically). Each scaling point runs in a fresh process so that its
peak RSS (``ru_maxrss``) is its own; the score matrix itself (m x n float64) is part of that peak.
``python -m peg_utils.bench --quick`` runs every step at toy sizes (a smoke test, nothing written).
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import subprocess
import sys
import time

import numpy as np

from .io import atomic_write
from .peglearn import TOL, learn_graph
from .repro import ROOT, git_commit

#: Scaling points (m, n); the last shows that working memory stays bounded at many specs (target:
#: 4,096 x 1,000 under 1 GB peak RSS, Z and the interpreter included).
SIZES = [(10**4, 16), (10**5, 16), (10**6, 16), (10**4, 32), (10**5, 32), (10**6, 32), (4096, 1000)]
QUICK_SIZES = [(1_000, 8)]


def literal_local_graph(scores, eps: float) -> np.ndarray:
    """Alg. 1, line by line: sort, then an edge from each spec to every lower one that it beats
    by at least eps (tolerance TOL). The benchmark's baseline and the tests' oracle."""
    n = len(scores)
    G = np.zeros((n, n))
    S = sorted(enumerate(scores), key=lambda p: -p[1])  # lines 3-5, stable order for ties
    for k in range(n - 1):
        phi, v = S[k]
        for j in range(k + 1, n):
            phi2, v2 = S[j]
            if v - v2 >= eps - TOL:
                G[phi, phi2] += v - v2
    return G


def literal_learn_graph(Z, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Alg. 2, line by line, over `literal_local_graph`: (mean graph G', reduced DAG G)."""
    graphs = [literal_local_graph(row, eps) for row in Z]
    Gp = sum(graphs) / len(graphs)
    n = Gp.shape[0]
    G = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            G[i, j] = max(0.0, Gp[i, j] - Gp[j, i])
            if G[i, j] < eps - TOL:
                G[i, j] = 0.0
    return Gp, G


def _best_of(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def speedup(m: int = 10_000, n: int = 16, eps: float = 0.1) -> dict:
    """Time learn_graph and the literal loop on the same Z (per row and per spec pair) and check
    that they agree to 1e-10."""
    Z = np.random.default_rng(0).normal(size=(m, n))
    t_loop = _best_of(lambda: literal_learn_graph(Z, eps), 1)
    t_vec = _best_of(lambda: learn_graph(Z, eps), 5)
    np.testing.assert_allclose(learn_graph(Z, eps).mean_graph, literal_learn_graph(Z, eps)[0], atol=1e-10)
    pairs = m * n * (n - 1) / 2
    return {"m": m, "n": n, "eps": eps, "literal_loop_s": round(t_loop, 4), "learn_graph_s": round(t_vec, 5),
            "speedup": round(t_loop / t_vec, 1), "ns_per_pair": round(t_vec / pairs * 1e9, 2)}


def measure(m: int, n: int) -> dict:
    """One scaling point (meant to run in its own process)."""
    Z = np.random.default_rng(1).normal(size=(m, n))
    seconds = _best_of(lambda: learn_graph(Z, 0.1), 3 if m * n <= 32 * 10**5 else 1)
    return {"m": m, "n": n, "seconds": round(seconds, 4), "Z_mb": round(Z.nbytes / 2**20, 1),
            "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(prog="python -m peg_utils.bench", description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="toy sizes, nothing written (a smoke test)")
    args = parser.parse_args(argv)
    report = {"git_commit": git_commit(), "python": platform.python_version(),
              "machine": f"{platform.machine()}, {platform.processor() or 'cpu'}", "numpy": np.__version__}
    print("learn_graph vs the literal Alg. 1 + Alg. 2 loop ...", flush=True)
    report["speedup"] = []
    for n in (16, 32):
        s = speedup(m=200 if args.quick else 10_000, n=n)
        report["speedup"].append(s)
        print(f"  m={s['m']} n={n}: loop {s['literal_loop_s']} s, learn_graph {s['learn_graph_s']} s, "
              f"speed-up {s['speedup']}x, {s['ns_per_pair']} ns per spec pair", flush=True)
    report["scaling"] = []
    for m, n in QUICK_SIZES if args.quick else SIZES:
        code = f"import json; from peg_utils.bench import measure; print(json.dumps(measure({m}, {n})))"
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
        point = json.loads(out)
        report["scaling"].append(point)
        print(f"  m={m:>8} n={n}: {point['seconds']:.3f} s, peak RSS {point['peak_rss_mb']} MB "
              f"(Z alone {point['Z_mb']} MB)", flush=True)
    print("MiR100-like PyBullet env, random actions ...", flush=True)
    from .experiments.mir import bench as bench_mir

    report["mir_env_steps_per_s"] = round(bench_mir.main(["--steps", "200", "--repeats", "1"] if args.quick else []), 1)
    print("MiR training, PPO and TD3 " + ("one after the other (a smoke test)" if args.quick else
                                          "side by side (both cores busy)") + " ...", flush=True)
    training = bench_mir.training_speed(*((2_048, 300) if args.quick else (60_000, 10_000)),
                                        env_steps_per_s=report["mir_env_steps_per_s"], side_by_side=not args.quick)
    report["mir_training"] = [{k: round(v, 3) if isinstance(v, float) else v for k, v in r.items()} for r in training]
    print(bench_mir.training_text(training), flush=True)
    if not args.quick:
        path = ROOT / "results" / "bench.json"
        atomic_write(path, lambda fh: fh.write((json.dumps(report, indent=1) + "\n").encode()))
        print(f"wrote {path}")
    return report


if __name__ == "__main__":
    main()
