"""Depth lookups on a bathymetry (used by planning transit checks, paper §5.1, and the sim)."""

from __future__ import annotations

import numpy as np

from .core import Bathymetry

__all__ = ["bilinear_depth", "depth_at"]


def bilinear_depth(
    north: np.ndarray,
    east: np.ndarray,
    depth: np.ndarray,
    qn: np.ndarray,
    qe: np.ndarray,
) -> np.ndarray:
    """Bilinear interpolation of grid depths at query points.

    Parameters
    ----------
    north : (ny,) float
        Ascending node northings [m].
    east : (nx,) float
        Ascending node eastings [m].
    depth : (ny, nx) float
        Node depths [m]; NaN = no data.
    qn, qe : array_like, same shape
        Query north, east [m].

    Returns
    -------
    ndarray, shape of ``qn``
        Depth [m]; NaN outside the grid or in a cell touching a no-data node.
    """
    qn = np.asarray(qn, dtype=float)
    qe = np.asarray(qe, dtype=float)
    fi = np.interp(qn, north, np.arange(north.size), left=np.nan, right=np.nan)
    fj = np.interp(qe, east, np.arange(east.size), left=np.nan, right=np.nan)
    inside = np.isfinite(fi) & np.isfinite(fj)
    out = np.full(np.broadcast(qn, qe).shape, np.nan)
    fi, fj = np.broadcast_arrays(fi, fj)
    fi, fj = fi[inside], fj[inside]
    i0 = np.minimum(np.floor(fi).astype(np.int64), north.size - 2)
    j0 = np.minimum(np.floor(fj).astype(np.int64), east.size - 2)
    ti, tj = fi - i0, fj - j0
    d00 = depth[i0, j0]
    d01 = depth[i0, j0 + 1]
    d10 = depth[i0 + 1, j0]
    d11 = depth[i0 + 1, j0 + 1]
    out[inside] = (1 - ti) * ((1 - tj) * d00 + tj * d01) + ti * ((1 - tj) * d10 + tj * d11)
    return out


def depth_at(b: Bathymetry, north: np.ndarray, east: np.ndarray) -> np.ndarray:
    """Depth [m] of the seabed/structure seen from above at ``(north, east)`` [m].

    Grid: bilinear (NaN outside or next to no-data). Mesh: a vertical ray cast down from above
    the mesh (embree); the first surface hit, so under an overhang it is the overhang's top.
    NaN where the ray misses.
    """
    north = np.asarray(north, dtype=float)
    east = np.asarray(east, dtype=float)
    if b.is_grid:
        return bilinear_depth(b.north, b.east, b.depth, north, east)
    qn, qe = np.broadcast_arrays(north, east)
    out = np.full(qn.shape, np.nan)
    if qn.size == 0:
        return out
    mesh = b.mesh
    top = float(mesh.bounds[0, 2]) - 1.0
    origins = np.column_stack([qn.ravel(), qe.ravel(), np.full(qn.size, top)])
    dirs = np.tile([0.0, 0.0, 1.0], (qn.size, 1))
    loc, ray, _ = mesh.ray.intersects_location(origins, dirs, multiple_hits=False)
    flat = out.reshape(-1)
    flat[ray] = loc[:, 2]
    return out
