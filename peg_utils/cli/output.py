"""The CLI's outputs: paths checked before any work, the drawing, atomic writes."""

from __future__ import annotations

import io
import os
from pathlib import Path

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


def render_graph(graph, title: str, suffix: str, uncertain=(), min_frequency: float = 0.8,
                hasse: bool = False) -> bytes:
    """The drawing of the graph as bytes in the format of ``suffix`` (nothing is written yet):
    300 dpi for raster formats, node size and figure size fitted to the labels and layers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import networkx as nx

    from .. import plotting

    full = graph.to_networkx()
    g = full
    if hasse:
        g = nx.transitive_reduction(full)
        g.add_weighted_edges_from((u, v, full[u][v]["weight"]) for u, v in g.edges)
    layers = list(nx.topological_generations(g)) or [[]]
    longest = max((len(s) for s in graph.specs), default=4)
    fig, ax = plt.subplots(figsize=(max(4.5, 2.0 * max(len(layer) for layer in layers)), max(3.5, 1.8 * len(layers))))
    rename = {s: f"{s}\n(w={w})" for s, w in zip(graph.specs, graph.weights)}
    g = nx.relabel_nodes(g, rename)
    plotting.draw_dag(g, ax=ax, title=title, node_size=max(1800, 170 * longest ** 1.5),
                      highlight=[(rename[u], rename[v]) for u, v in uncertain if g.has_edge(rename[u], rename[v])])
    if uncertain:
        from matplotlib.lines import Line2D

        ax.legend([Line2D([], [], color="crimson", ls="--")], [f"edge in < {min_frequency:.0%} of bootstrap resamples"],
                  loc="upper center", bbox_to_anchor=(0.5, 0.0), fontsize=8, frameon=False)
    buf = io.BytesIO()
    fig.savefig(buf, format=suffix, dpi=300, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def write_output(path: Path, data: bytes) -> None:
    try:
        atomic_write(path, lambda fh: fh.write(data))
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}; the previous file (if any) is kept") from None


