"""The CLI's outputs: paths checked before any work, the drawing, atomic writes."""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np

from ..io import atomic_write, refuse_overwrite
from .scores import InputError


def check_outputs(outputs: dict[str, Path | None], force: bool) -> None:
    """Every output path is usable before any work is done (one error line names path and fix)."""
    given = {flag: p for flag, p in outputs.items() if p is not None}
    if len({p.resolve() for p in given.values()}) < len(given):
        raise InputError(f"{' and '.join(given)} are the same file ({next(iter(given.values()))}); "
                         "give them different names")
    for flag, path in given.items():
        folder = path.parent
        if path.is_dir():
            example = path / ("graph.json" if flag == "--out" else "graph.png")
            raise InputError(f"{flag} {path} is a folder; give a file name, e.g. {example}")
        if not folder.exists():
            raise InputError(f"{flag} {path}: the folder {folder} does not exist; create it first (mkdir -p {folder})")
        if not folder.is_dir():
            raise InputError(f"{flag} {path}: {folder} is not a folder")
        if not os.access(folder, os.W_OK):
            raise InputError(f"{flag} {path}: cannot write into {folder} (permission denied)")
    if "--png" in given:
        formats = image_formats()
        suffix = given["--png"].suffix.lower().lstrip(".")
        if suffix not in formats:
            raise InputError(f"--png {given['--png']}: unknown image format {('.' + suffix) if suffix else '(none)'}; "
                             f"use one of {', '.join('.' + f for f in sorted(formats))}")
    try:
        refuse_overwrite(given.values(), force, "pass --force to overwrite it")
    except FileExistsError as err:
        raise InputError(str(err)) from None


def image_formats() -> set[str]:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    return set(Figure().canvas.get_supported_filetypes())


def graph_figure(graph, title: str, uncertain=(), min_frequency: float = 0.8, hasse: bool = False):
    """The figure of the graph (`plotting.draw_dag`, sized to its labels); ``uncertain`` edges dashed with
    a key under the drawing; ``hasse``: without transitive edges, but uncertain ones are kept."""
    import matplotlib

    matplotlib.use("Agg")
    from .. import plotting

    shown = hasse_graph(graph, keep=uncertain) if hasse else graph
    return plotting.draw_dag(shown, title=title, highlight=list(uncertain),
                             highlight_label=f"edge in < {min_frequency:.0%} of bootstrap resamples").figure


def hasse_graph(graph, keep=()):
    """``graph`` without its transitive edges (plus the ``keep`` edges): the same specs, mean graph and
    eq. 2 weights (a transitive reduction keeps every ancestor), fewer arrows to draw."""
    import networkx as nx

    from ..peglearn import PerformanceGraph

    index = {s: k for k, s in enumerate(graph.specs)}
    kept = np.zeros(graph.adjacency.shape, dtype=bool)
    for u, v in {*nx.transitive_reduction(graph.to_networkx()).edges(), *map(tuple, keep)}:
        kept[index[u], index[v]] = True
    return PerformanceGraph(graph.specs, graph.eps, graph.mean_graph, np.where(kept, graph.adjacency, 0.0))


def render_graph(graph, title: str, suffix: str, uncertain=(), min_frequency: float = 0.8,
                 hasse: bool = False) -> bytes:
    """`graph_figure` as bytes in the format of ``suffix`` (nothing is written yet), 300 dpi for raster formats."""
    import matplotlib.pyplot as plt

    fig = graph_figure(graph, title, uncertain, min_frequency, hasse)
    buf = io.BytesIO()
    fig.savefig(buf, format=suffix, dpi=300)
    plt.close(fig)
    return buf.getvalue()


def write_output(path: Path, data: bytes) -> None:
    try:
        atomic_write(path, lambda fh: fh.write(data))
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}; the previous file (if any) is kept") from None


