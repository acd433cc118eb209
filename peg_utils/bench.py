"""`make bench`: learn_graph against the literal Alg. 1 + Alg. 2 loop, its time/memory scaling, and
the MiR env's steps/s (`peg_utils.experiments.mir.bench`).

Writes ``results/bench.json``. Each scaling point runs in a fresh process so that its peak RSS
(``ru_maxrss``) is its own; the score matrix itself (m x n float64) is part of that peak.
"""

from __future__ import annotations

import importlib.util
import json
import platform
import resource
import subprocess
import sys
import time

import numpy as np

from .experiments.mir import bench as bench_mir
from .peglearn import learn_graph
from .repro import ROOT, git_commit

SIZES = [(10**4, 16), (10**5, 16), (10**6, 16), (10**4, 32), (10**5, 32), (10**6, 32)]


def _oracle():
    """The literal transcription kept in tests/test_peglearn.py (the tests' oracle)."""
    spec = importlib.util.spec_from_file_location("peg_oracle", ROOT / "tests" / "test_peglearn.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.oracle_global


def _best_of(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def speedup(m: int = 10_000, n: int = 16, eps: float = 0.1) -> dict:
    """Time learn_graph and the literal loop on the same Z and check they agree."""
    Z = np.random.default_rng(0).normal(size=(m, n))
    oracle = _oracle()
    t_loop = _best_of(lambda: oracle(Z, eps), 1)
    t_vec = _best_of(lambda: learn_graph(Z, eps), 5)
    np.testing.assert_allclose(learn_graph(Z, eps).mean_graph, oracle(Z, eps)[0], atol=1e-10)
    return {"m": m, "n": n, "eps": eps, "literal_loop_s": round(t_loop, 4),
            "learn_graph_s": round(t_vec, 5), "speedup": round(t_loop / t_vec, 1)}


def measure(m: int, n: int) -> dict:
    """One scaling point (meant to run in its own process)."""
    Z = np.random.default_rng(1).normal(size=(m, n))
    seconds = _best_of(lambda: learn_graph(Z, 0.1), 3 if m <= 10**5 else 1)
    return {"m": m, "n": n, "seconds": round(seconds, 4), "Z_mb": round(Z.nbytes / 2**20, 1),
            "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)}


def main() -> None:
    report = {"git_commit": git_commit(), "python": platform.python_version(),
              "machine": f"{platform.machine()}, {platform.processor() or 'cpu'}", "numpy": np.__version__}
    print("learn_graph vs the literal Alg. 1 + Alg. 2 loop ...", flush=True)
    report["speedup"] = s = speedup()
    print(f"  m={s['m']} n={s['n']}: loop {s['literal_loop_s']} s, learn_graph {s['learn_graph_s']} s, "
          f"speed-up {s['speedup']}x", flush=True)
    report["scaling"] = []
    for m, n in SIZES:
        code = f"import json; from peg_utils.bench import measure; print(json.dumps(measure({m}, {n})))"
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
        point = json.loads(out)
        report["scaling"].append(point)
        print(f"  m={m:>8} n={n}: {point['seconds']:.3f} s, peak RSS {point['peak_rss_mb']} MB "
              f"(Z alone {point['Z_mb']} MB)", flush=True)
    print("MiR100-like PyBullet env, random actions ...", flush=True)
    report["mir_env_steps_per_s"] = round(bench_mir.main([]), 1)
    path = ROOT / "results" / "bench.json"
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
