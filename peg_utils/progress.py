"""Progress bars that update live in a terminal or notebook and leave one line in a saved notebook.

``progress(iterable, desc=...)`` is tqdm (a widget in a live Jupyter kernel, text elsewhere). While
the harness executes a notebook (``PEG_PROGRESS=final``), it prints only the loop's final line
("bootstrap: 3/3 in 12 s"), so a committed notebook holds no widget state and no stream of updates.
"""

from __future__ import annotations

import os
import sys
import time

PROGRESS_VARIABLE = "PEG_PROGRESS"


class FinalLine:
    """A tqdm stand-in that prints one line when the loop ends (or is closed): done/total and the time."""

    def __init__(self, iterable=None, total: int | None = None, desc: str = "", unit: str = "it"):
        self.iterable, self.desc, self.unit, self.n, self.closed = iterable, desc, unit, 0, False
        self.total = len(iterable) if total is None and hasattr(iterable, "__len__") else total
        self.start = time.time()

    def __iter__(self):
        for item in self.iterable:
            yield item
            self.n += 1
        self.close()

    def update(self, n: int = 1) -> None:
        self.n += n

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            total = f"/{self.total}" if self.total is not None else ""
            print(f"{self.desc}: {self.n}{total} {self.unit} in {time.time() - self.start:.0f} s",
                  file=sys.stdout, flush=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def progress(iterable=None, total: int | None = None, desc: str = "", unit: str = "it", disable: bool = False,
             **tqdm_kwargs):
    """A progress bar over ``iterable`` (or a manual one, with ``update``/``close``); see the module doc."""
    if disable:
        from tqdm import tqdm

        return tqdm(iterable, total=total, disable=True)
    if os.environ.get(PROGRESS_VARIABLE) == "final":
        return FinalLine(iterable, total=total, desc=desc, unit=unit)
    from tqdm.auto import tqdm

    return tqdm(iterable, total=total, desc=desc, unit=unit, **tqdm_kwargs)
