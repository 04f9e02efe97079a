"""Figures of a Monte-Carlo campaign (``auvcover sweep``): the distribution of each per-run
figure for each value of a campaign parameter (matplotlib object API on the Agg canvas)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .plots import _new, figure_bytes  # noqa: E402

__all__ = ["plot_distributions", "distribution_png"]

#: width [in] of a distribution figure at the sweep page's full width (its 4 panels of 3 in)
_PAGE_IN = 13.5


def plot_distributions(
    parameter: str,
    groups: Mapping[str, Mapping[str, Sequence[float]]],
    metrics: Sequence[tuple[str, str]],
) -> Figure:
    """One panel per metric: a box plot and the runs as points, one box per parameter value.

    Parameters
    ----------
    parameter : the parameter's name (x axis).
    groups : parameter value → metric key → per-run values (finished runs only).
    metrics : (metric key, axis label) of each panel, in order.
    """
    labels = list(groups)
    width = max(3.0, 0.55 * len(labels) + 1.6)
    # the page shows about _PAGE_IN inches at full size: with many boxes a panel is wide, and
    # fewer panels a row keep the labels legible instead of scaling the whole figure down
    ncols = min(4, len(metrics), max(2, int(_PAGE_IN // width)))
    nrows = -(-len(metrics) // ncols)
    fig = _new((ncols * width, 2.8 * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    rng = np.random.default_rng(0)  # jitter of the points only
    for ax, (key, label) in zip(axes, metrics, strict=False):
        data = [np.asarray(groups[v].get(key, []), dtype=float) for v in labels]
        pos = np.arange(1, len(labels) + 1)
        keep = [i for i, d in enumerate(data) if d.size]
        if keep:
            ax.boxplot(
                [data[i] for i in keep],
                positions=pos[keep],
                widths=0.5,
                showfliers=False,
                medianprops={"color": "#c44e52"},
            )
        for i, d in enumerate(data):
            if d.size:
                ax.scatter(
                    pos[i] + rng.uniform(-0.12, 0.12, d.size), d, s=8, alpha=0.5, color="#4c72b0"
                )
        ax.set_xticks(pos, [str(v) for v in labels], rotation=30 if len(labels) > 4 else 0)
        ax.set_xlim(0.4, len(labels) + 0.6)
        ax.set_title(label, fontsize=9)
        ax.set_xlabel(parameter, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, axis="y", alpha=0.3)
    for ax in axes[len(metrics) :]:
        ax.set_visible(False)
    return fig


def distribution_png(
    parameter: str,
    groups: Mapping[str, Mapping[str, Sequence[float]]],
    metrics: Sequence[tuple[str, str]],
    dpi: int = 90,
) -> bytes:
    """:func:`plot_distributions` as PNG bytes."""
    return figure_bytes(plot_distributions(parameter, groups, metrics), "png", dpi)
