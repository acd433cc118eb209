"""Stopping a long command stops its workers: SIGTERM (``kill PID``, a batch system's stop) to a process that
waits on joblib workers leaves them running, orphaned, for as long as their jobs take (hours of training
beside a restarted run of the same jobs). `workers_end_with_the_run` turns that signal into SystemExit, so
joblib aborts and kills its workers on the way out.

A signal handler belongs to a program's entry point, not to a library call, so the commands that run for hours
(`peg_utils.experiments.mir.paper_budget`) use it and `peg_utils.rl.runs.run_parallel` does not: inside a Jupyter
kernel, for one, IPython would catch the SystemExit and the kernel would outlive its SIGTERM.
"""

from __future__ import annotations

import contextlib
import signal
import threading


@contextlib.contextmanager
def workers_end_with_the_run():
    """While the block runs, SIGTERM raises SystemExit(128 + SIGTERM) in the main thread (where Python takes
    signals; elsewhere nothing changes); the previous handler comes back afterwards."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, _frame):
        raise SystemExit(128 + signum)

    before = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, before)
