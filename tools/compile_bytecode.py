"""Compile to bytecode what the tests and notebooks import, once, at `make setup`.

The lock holds about 15,600 Python files and the tests import about a third of them. Compiling every
file at install (uv's ``--compile-bytecode``) took most of the setup time; compiling none leaves each test
process to compile the same modules again, and where PYTHONDONTWRITEBYTECODE is set, again in every
run. So this script imports every ``peg_utils`` module and the libraries they and the tests use, runs
the few things that import more on first use (an optimiser step, a figure saved as PNG and PDF, a
property test, a notebook kernel), and compiles the test tooling's packages whole. The torch half runs
in a second process beside the rest, and compiles the tooling when it is done. Run it with bytecode
writing allowed (`make setup` unsets PYTHONDONTWRITEBYTECODE).
"""

import compileall
import importlib
import importlib.util
import os
import pkgutil
import re
import subprocess
import sys

os.environ.setdefault("MPLBACKEND", "Agg")

#: The two halves share little: networkx and rtamt join torch's half because neither imports pandas or scipy
#: (what one half compiles, the other would compile again if it imported it at the same time).
TORCH_SIDE = ("torch", "stable_baselines3", "gymnasium", "pybullet", "networkx", "rtamt")
REST = ("pandas", "scipy.stats", "statsmodels.formula.api", "sklearn.cluster", "sklearn.svm", "matplotlib.pyplot",
        "pytest", "xdist", "nbval.plugin", "nbformat", "nbclient", "papermill", "jupyter_client",
        "ipykernel.kernelapp", "debugpy", "IPython.display", "ipywidgets", "tqdm.auto", "hypothesis",
        "hypothesis.strategies", "hypothesis.extra.numpy", "distributed", "dask")
#: The test tooling's packages, compiled whole (about 900 files outside their tests): their modules load as
#: plugins, magics, tracebacks and dashboards in many short-lived processes, more than imports can list.
TOOLING = ("_pytest", "pluggy", "xdist", "execnet", "nbval", "ipykernel", "jupyter_client", "zmq", "IPython",
           "stack_data", "executing", "pure_eval", "asttokens", "prometheus_client", "distributed", "dask", "joblib")


def torch_side() -> None:
    for name in TORCH_SIDE:
        importlib.import_module(name)
    import torch

    net = torch.nn.Linear(2, 1)
    optimiser = torch.optim.Adam(net.parameters())  # the first step imports torch._dynamo and sympy
    net(torch.zeros(1, 2)).sum().backward()
    optimiser.step()


def rest() -> None:
    for name in REST:
        importlib.import_module(name)
    import matplotlib.pyplot as plt

    fig = plt.figure()
    for fmt in ("png", "pdf"):  # PDF output imports fontTools
        fig.savefig(os.devnull, format=fmt)
    from hypothesis import given, strategies

    given(strategies.integers())(lambda x: None)()  # a property test imports hypothesis' engine
    from jupyter_client.manager import start_new_kernel

    # a notebook's kernel imports ipykernel's and debugpy's modules
    kernel, client = start_new_kernel(stderr=subprocess.DEVNULL)
    client.stop_channels()
    kernel.shutdown_kernel(now=True)


def tooling() -> None:
    for name in TOOLING:
        folder = importlib.util.find_spec(name).submodule_search_locations[0]
        compileall.compile_dir(folder, quiet=1, workers=0, rx=re.compile(r"[/\\]tests?[/\\]"))


def package() -> None:
    import peg_utils

    for module in pkgutil.walk_packages(peg_utils.__path__, "peg_utils."):
        if not module.name.endswith("__main__"):  # `python -m peg_utils` would run the CLI
            importlib.import_module(module.name)


def main() -> None:
    if sys.flags.dont_write_bytecode:
        raise SystemExit("compile_bytecode.py: bytecode writing is off (PYTHONDONTWRITEBYTECODE): nothing written")
    if sys.argv[1:] == ["torch"]:  # the shorter half, so it compiles the tooling too
        torch_side()
        return tooling()
    other = subprocess.Popen([sys.executable, __file__, "torch"])
    rest()
    if other.wait() != 0:
        raise SystemExit(f"compile_bytecode.py: the torch half or the tooling failed (exit {other.returncode})")
    package()
    print(f"compile_bytecode.py: the bytecode of {len(sys.modules)} imported modules is written")


if __name__ == "__main__":
    main()
