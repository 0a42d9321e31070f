"""Figures of the evaluation (``accuracy.png``: the curves of the paper's
Fig. 10).

Drawn on a bare :class:`matplotlib.figure.Figure` (the Agg canvas), so
nothing here selects a backend or touches pyplot's global state.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from qsrsim.core.util import atomic_output


def plot_accuracy(summary, methods, sizes, path: Path, title: str) -> None:
    """Accuracy against training size per method, mean with a +-1 std band.

    ``summary`` is :func:`qsrsim.pipeline.evaluate.summarise`'s mapping.
    """
    fig = Figure(figsize=(8, 5), dpi=110)
    ax = fig.subplots()
    cmap = matplotlib.colormaps["tab10"]
    for i, m in enumerate(methods):
        pts = [(s, *summary[(m.key, s)][:2]) for s in sizes
               if summary[(m.key, s)][0] is not None]
        if not pts:
            continue
        xs, mean, std = (np.array(v, dtype=float) for v in zip(*pts))
        style = dict(lw=2.6, marker="o") if m.key == "nbins" else dict(lw=1.4, marker=".")
        ax.plot(xs, 100 * mean, color=cmap(i % 10), label=m.label, **style)
        ax.fill_between(xs, 100 * (mean - std), 100 * (mean + std), color=cmap(i % 10),
                        alpha=0.15, lw=0)
    ax.axhline(50, color="0.5", lw=0.8, ls="--")
    ax.set_xlabel("training instances")
    ax.set_ylabel("accuracy on the balanced test set (%)")
    ax.set_title(title)
    ax.set_ylim(30, 100)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8, ncol=2)
    fig.tight_layout()
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png")
