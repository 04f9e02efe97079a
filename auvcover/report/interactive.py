"""The interactive 3D view of ``report.html`` (plotly, rotate and zoom in the browser).

The structure (the true world clipped to the view box and decimated by vertex clustering),
the planned paths, the true and estimated tracks, and the target faces: imaged ones coloured
by best incidence (with its colorbar), the rest grey. The page embeds plotly.js once
(:func:`plotly_js`, no network); :func:`view_3d_div` returns the figure's ``<div>`` and the
script that draws it. Axes: east, north, −depth [m], at equal scale.
"""

from __future__ import annotations

import base64
import json
from typing import TYPE_CHECKING

import numpy as np
import trimesh

if TYPE_CHECKING:
    from .core import Report

__all__ = ["plotly_js", "view_3d_div", "decimate", "DIV_ID"]

#: id of the 3D view's <div> in report.html
DIV_ID = "view3d-interactive"
#: at most this many structure faces after decimation
_MAX_STRUCTURE_FACES = 30_000
#: at most this many points per drawn track
_MAX_TRACK_POINTS = 4_000


def plotly_js() -> str:
    """plotly.js, minified, to inline once in the page."""
    from plotly.offline import get_plotlyjs

    return get_plotlyjs()


def decimate(mesh: trimesh.Trimesh, max_faces: int) -> trimesh.Trimesh:
    """Vertex-clustering decimation: vertices snapped to a grid, merged, degenerate and
    duplicate faces dropped, the cell doubled until at most ``max_faces`` remain."""
    if len(mesh.faces) <= max_faces:
        return mesh
    extent = float(np.max(mesh.extents)) or 1.0
    cell = extent * np.sqrt(2.0 / max(max_faces, 1)) / 2.0
    for _ in range(20):
        g = np.floor((mesh.vertices - mesh.bounds[0]) / cell).astype(np.int64)
        dims = g.max(axis=0) + 1
        key = (g[:, 0] * dims[1] + g[:, 1]) * dims[2] + g[:, 2]  # one integer per cell
        uniq, inv = np.unique(key, return_inverse=True)
        inv = inv.reshape(-1)
        count = np.bincount(inv, minlength=len(uniq))[:, None]
        verts = (
            np.column_stack(
                [
                    np.bincount(inv, weights=mesh.vertices[:, a], minlength=len(uniq))
                    for a in range(3)
                ]
            )
            / count
        )
        f = inv[mesh.faces]
        ok = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
        f = np.sort(f[ok], axis=1)
        n = np.int64(len(uniq))
        _, first = np.unique((f[:, 0] * n + f[:, 1]) * n + f[:, 2], return_index=True)
        f = f[np.sort(first)]
        if len(f) <= max_faces:
            # np.sort above lost the winding, irrelevant for a shaded view
            return trimesh.Trimesh(verts, f, process=False)
        cell *= 1.5
    return trimesh.Trimesh(verts, f, process=False)


def _clip(mesh: trimesh.Trimesh, box_ne: np.ndarray) -> trimesh.Trimesh:
    c = mesh.triangles_center
    m = (
        (c[:, 0] >= box_ne[0, 0])
        & (c[:, 0] <= box_ne[1, 0])
        & (c[:, 1] >= box_ne[0, 1])
        & (c[:, 1] <= box_ne[1, 1])
    )
    sub = mesh.submesh([np.flatnonzero(m)], append=True) if m.any() else mesh
    return sub if isinstance(sub, trimesh.Trimesh) else mesh


def _every(p: np.ndarray, k: int) -> np.ndarray:
    if len(p) <= k:
        return p
    return p[np.unique(np.linspace(0, len(p) - 1, k).astype(np.int64))]


def _array(a: np.ndarray) -> dict:
    """A plotly.js typed array (``{dtype, bdata}``: base64 of the little-endian values),
    4× smaller in the page than a JSON list of numbers."""
    a = np.ascontiguousarray(a)
    kind = {"f": "f4", "i": "i4", "u": "i4"}[a.dtype.kind]
    a = a.astype("<" + kind, copy=False)
    return {"dtype": kind, "bdata": base64.b64encode(a.tobytes()).decode("ascii")}


def _line(p: np.ndarray, name: str, colour: str, width: float, dash: str | None = None) -> dict:
    p = _every(np.asarray(p, dtype=float), _MAX_TRACK_POINTS)
    p = p[np.isfinite(p).all(axis=1)]
    return {
        "type": "scatter3d",
        "x": _array(p[:, 1]),
        "y": _array(p[:, 0]),
        "z": _array(-p[:, 2]),
        "mode": "lines",
        "name": name,
        "line": {"color": colour, "width": width, **({"dash": dash} if dash else {})},
    }


def _mesh(v: np.ndarray, f: np.ndarray, name: str, **kw) -> dict:
    return {
        "type": "mesh3d",
        "x": _array(v[:, 1]),
        "y": _array(v[:, 0]),
        "z": _array(-v[:, 2]),
        "i": _array(f[:, 0]),
        "j": _array(f[:, 1]),
        "k": _array(f[:, 2]),
        "name": name,
        "showlegend": True,
        "flatshading": True,
        **kw,
    }


def view_3d_div(rep: Report) -> str | None:
    """The figure's ``<div>`` and drawing script (plotly.js not included), or None when
    there is nothing 3D to show (no world mesh).

    The figure is written as plotly.js JSON directly (traces ``mesh3d`` and ``scatter3d``),
    without plotly's Python figure objects: their validation cost ~1 s for this page.
    """
    from .plots import _subsample, _view_box

    mesh = rep.world_mesh
    if mesh is None:
        return None
    log = rep.log
    box = _view_box(log, mesh)
    s = decimate(_clip(mesh, box), _MAX_STRUCTURE_FACES)
    v, f = np.asarray(s.vertices, dtype=np.float32), np.asarray(s.faces, dtype=np.int32)
    traces = [
        _mesh(
            v,
            f,
            f"structure ({len(f)} faces)",
            color="#b9a27d",
            opacity=0.45,
            hoverinfo="skip",
        )
    ]
    cov = rep.coverage
    if cov is not None and len(cov.faces) and cov.triangles is not None:
        sel = _subsample(len(cov.faces), rep.config.figures.max_mesh_faces)
        inc = np.degrees(cov.best_incidence_rad[sel])
        tri = cov.triangles[sel]
        im = np.isfinite(inc)
        if im.any():
            pv = tri[im].reshape(-1, 3).astype(np.float32)
            traces.append(
                _mesh(
                    pv,
                    np.arange(len(pv), dtype=np.int32).reshape(-1, 3),
                    "imaged target faces",
                    intensity=_array(inc[im].astype(np.float32)),
                    intensitymode="cell",
                    colorscale="Viridis",
                    cmin=0.0,
                    cmax=90.0,
                    colorbar={"title": {"text": "best incidence [deg]"}, "len": 0.6},
                )
            )
        if (~im).any():
            pv = tri[~im].reshape(-1, 3).astype(np.float32)
            traces.append(
                _mesh(
                    pv,
                    np.arange(len(pv), dtype=np.int32).reshape(-1, 3),
                    "target faces not imaged",
                    color="#9a9a9a",
                )
            )
    if log.plan is not None:
        for n, lp in enumerate(log.plan.loops):
            path = np.column_stack([lp.path, np.full(len(lp.path), lp.depth_m)])
            tr = _line(path, "planned paths", "#ff7f0e", 3, "dash")
            tr.update(legendgroup="plan", showlegend=n == 0)
            traces.append(tr)
    traces.append(_line(log.est_pose[:, :3], "navigation estimate", "#4c72b0", 2))
    traces.append(_line(log.true_pose[:, :3], "true track", "#c44e52", 3))
    layout = {
        "height": 720,
        "margin": {"l": 0, "r": 0, "t": 30, "b": 0},
        "title": {"text": "3D view (drag to rotate, scroll to zoom)", "x": 0.01},
        "legend": {"x": 0.0, "y": 1.0, "bgcolor": "rgba(255,255,255,0.7)"},
        "scene": {
            "aspectmode": "data",
            "xaxis": {"title": {"text": "east [m]"}},
            "yaxis": {"title": {"text": "north [m]"}},
            "zaxis": {"title": {"text": "−depth [m]"}},
        },
    }
    config = {"displaylogo": False, "responsive": True}
    payload = json.dumps([traces, layout, config], separators=(",", ":")).replace("</", "<\\/")
    return (
        f'<div id="{DIV_ID}" class="plotly-graph-div" style="height:720px;width:100%"></div>\n'
        f'<script type="text/javascript">(function(){{const a={payload};'
        f'Plotly.newPlot("{DIV_ID}",a[0],a[1],a[2]);}})();</script>'
    )
