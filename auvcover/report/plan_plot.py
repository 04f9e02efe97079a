"""Figure of a coverage plan, like the paper's Fig. 11 (paper §5.1).

Top view: shaded bathymetry (hillshade under a depth colour map) or the mesh's triangles,
the intersection edges and offset paths coloured by level, numbered start points with the
heading faced, and the transits. Side view: the structure's profile (shallowest and deepest depth
across east, against north) with the levels and the band each one images (Δλ).
"""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.colors import LightSource  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..bathymetry.core import Bathymetry  # noqa: E402
from ..planning.types import CoveragePlan  # noqa: E402

__all__ = ["plot_plan"]


def _profile(bathy: Bathymetry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(north, shallowest, deepest depth across east) [m] for the side view."""
    if bathy.is_grid:
        d = bathy.depth
        lo = np.where(np.isfinite(d), d, np.inf).min(axis=1)
        hi = np.where(np.isfinite(d), d, -np.inf).max(axis=1)
        return (
            bathy.north,
            np.where(np.isfinite(lo), lo, np.nan),
            np.where(np.isfinite(hi), hi, np.nan),
        )
    v = bathy.mesh.vertices
    edges = np.linspace(v[:, 0].min(), v[:, 0].max(), 200)
    idx = np.clip(np.digitize(v[:, 0], edges) - 1, 0, len(edges) - 2)
    lo = np.full(len(edges) - 1, np.nan)
    hi = np.full(len(edges) - 1, np.nan)
    np.fmin.at(lo, idx, v[:, 2])
    np.fmax.at(hi, idx, v[:, 2])
    keep = np.isfinite(lo)
    mid = 0.5 * (edges[:-1] + edges[1:])
    return mid[keep], lo[keep], hi[keep]


def plot_plan(
    bathy: Bathymetry,
    plan: CoveragePlan,
    path: str | os.PathLike[str],
    title: str | None = None,
    fmt: str | None = None,
) -> None:
    """Write the plan figure to ``path`` (format ``fmt``, default from the extension)."""
    fig = plan_figure(bathy, plan, title)
    fig.savefig(path, dpi=110, format=fmt)


def plan_figure(bathy: Bathymetry, plan: CoveragePlan, title: str | None = None) -> Figure:
    """The plan figure (module docstring) as a matplotlib Figure on the Agg canvas."""
    fig = Figure(figsize=(13, 6.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax, side = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.35, 1]})
    dmin, dmax = bathy.depth_range_m
    if bathy.is_grid:
        d = bathy.depth
        ls = LightSource(azdeg=315, altdeg=45)
        extent = [bathy.east[0], bathy.east[-1], bathy.north[0], bathy.north[-1]]
        cell = bathy.cell_size_m or 1.0
        elev = np.where(np.isfinite(d), -d, np.nanmax(-d))
        # hillshade expects row 0 at the top (north); the grid's row 0 is south
        shade = ls.hillshade(elev[::-1], vert_exag=3.0, dx=cell, dy=cell)
        ax.imshow(shade, extent=extent, cmap="gray", origin="upper")
        im = ax.imshow(
            np.ma.masked_invalid(d),
            extent=extent,
            origin="lower",
            cmap="viridis_r",
            alpha=0.55,
            vmin=dmin,
            vmax=dmax,
        )
        land = np.where(np.isfinite(d), np.nan, 1.0)
        ax.imshow(land, extent=extent, origin="lower", cmap="Oranges", vmin=0, vmax=2, alpha=0.9)
    else:
        m = bathy.mesh
        depth_f = m.triangles[:, :, 2].mean(axis=1)
        im = ax.tripcolor(
            m.vertices[:, 1],
            m.vertices[:, 0],
            m.faces,
            facecolors=depth_f,
            cmap="viridis_r",
            alpha=0.7,
            edgecolors="none",
            vmin=dmin,
            vmax=dmax,
        )
    fig.colorbar(im, ax=ax, label="depth [m]", shrink=0.8)
    levels = sorted(set(plan.levels_m))
    cmap = matplotlib.colormaps["autumn" if len(levels) < 2 else "plasma"]
    colour = {d: cmap(0.15 + 0.7 * i / max(len(levels) - 1, 1)) for i, d in enumerate(levels)}
    labelled: set[float] = set()
    for i, lp in enumerate(plan.loops):
        c = colour[lp.depth_m]
        ax.plot(lp.contour[:, 1], lp.contour[:, 0], color=c, lw=0.8, ls=":", alpha=0.9)
        label = f"λ = {lp.depth_m:.1f} m" if lp.depth_m not in labelled else None
        labelled.add(lp.depth_m)
        ax.plot(lp.path[:, 1], lp.path[:, 0], color=c, lw=1.8, label=label)
        s = lp.start
        ax.plot(s[1], s[0], "o", ms=7, mfc="white", mec="k", zorder=5)
        ax.annotate(
            str(i + 1),
            (s[1], s[0]),
            xytext=(5, 5),
            textcoords="offset points",
            fontsize=9,
            fontweight="bold",
            zorder=6,
        )
        # arrow along the track at the start (the vehicle faces the rock, on the left)
        if len(lp.path) > 1:
            dn, de = lp.path[1] - lp.path[0]
            norm = np.hypot(dn, de) or 1.0
            scale = 0.04 * float(np.ptp(bathy.bounds_ne[:, 1]) or 1.0)
            ax.annotate(
                "",
                xy=(s[1] + scale * de / norm, s[0] + scale * dn / norm),
                xytext=(s[1], s[0]),
                arrowprops={"arrowstyle": "->", "color": "k", "lw": 1.2},
                zorder=6,
            )
    for k, t in enumerate(plan.transits):
        w = t.waypoints
        ax.plot(
            w[:, 1],
            w[:, 0],
            "--",
            color="k" if t.resolution == "direct" else "crimson",
            lw=1.0,
            label=("transit" if k == 0 else None),
        )
    if plan.transits:
        w0 = plan.transits[0].waypoints[0]
        ax.plot(w0[1], w0[0], "k^", ms=9, label="launch")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal")
    ax.set_title(title or f"plan: Ω = {plan.params.offset_m:g} m, Δλ = {plan.delta_lambda_m:.2f} m")
    ax.legend(loc="upper right", fontsize=8, framealpha=0.85)

    n, prof, deepest = _profile(bathy)
    half = 0.5 * plan.delta_lambda_m / max(1.0 - plan.params.overlap, 1e-9)
    bottom = max(dmax, max(levels) + half) + 1.0
    # below the deepest point of a cross-row everything is rock; between the shallowest and
    # the deepest, rock somewhere across east (the structure seen from the side)
    side.fill_between(n, deepest, bottom, color="saddlebrown", alpha=0.7, lw=0, label="rock")
    side.fill_between(
        n, prof, deepest, color="saddlebrown", alpha=0.3, lw=0, label="rock somewhere across east"
    )
    side.plot(n, prof, color="saddlebrown", lw=1.0)
    for d in levels:
        side.axhline(d, color=colour[d], lw=1.8, label=f"λ = {d:.1f} m")
        side.axhspan(d - half, d + half, color=colour[d], alpha=0.12)
    side.set_ylim(bottom, max(min(dmin, min(levels) - half) - 1.0, -0.5))
    side.set_xlabel("north [m]")
    side.set_ylabel("depth [m]")
    side.set_title("side view: levels and imaged bands")
    side.legend(loc="lower right", fontsize=8)
    side.grid(alpha=0.3)
    return fig
