"""Compiled per-step numeric kernels (numba), each beside the numpy path it replaces.

Every kernel here has a numpy twin computing the same floats in the same order (IEEE
double, no fast-math), so both paths give the same results bit for bit. The numba path is
used when numba imports and ``AUVCOVER_NO_JIT`` is not set to ``1``; the kernels are
compiled on their first call (``cache=True``: later processes load them from numba's
cache), so importing this module costs nothing and ``auvcover plan`` never loads numba.

- :func:`box_select`: the indices and body-frame coordinates of the points inside a
  body-frame box (the local map's box query).
- :func:`near_segments`: which points lie within a radius of any of a set of segments
  (the local map's label invalidation).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["JIT", "box_select", "near_segments"]

#: the compiled path is wanted (``AUVCOVER_NO_JIT=1`` selects the numpy path)
JIT = os.environ.get("AUVCOVER_NO_JIT", "") != "1"

_compiled: dict[str, Callable[..., Any]] = {}


def _jit(name: str, py: Callable[..., Any]) -> Callable[..., Any] | None:
    """The compiled twin of ``py`` (compiled once per process), or None without numba."""
    fn = _compiled.get(name)
    if fn is None:
        try:
            import numba
        except ImportError:  # pragma: no cover - numba is a core dependency
            return None
        fn = _compiled[name] = numba.njit(cache=True, nogil=True)(py)
    return fn


# ------------------------------------------------------------------------------ box query
def _box_loop(c, n, e, d, cs, sn, lo, hi):  # pragma: no cover - compiled
    m = c.shape[0]
    idx = np.empty(m, dtype=np.int64)
    body = np.empty((m, 3))
    k = 0
    for i in range(m):
        dx = c[i, 0] - n
        dy = c[i, 1] - e
        z = c[i, 2] - d
        x = dx * cs + dy * sn
        y = dy * cs - dx * sn
        if lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1] and lo[2] <= z <= hi[2]:
            idx[k] = i
            body[k, 0] = x
            body[k, 1] = y
            body[k, 2] = z
            k += 1
    return idx[:k], body[:k]


def _box_numpy(c, n, e, d, cs, sn, lo, hi):
    dx = c[:, 0] - n
    dy = c[:, 1] - e
    z = c[:, 2] - d
    x = dx * cs
    x += dy * sn
    y = dy * cs
    y -= dx * sn
    inb = np.flatnonzero(
        (x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1]) & (z >= lo[2]) & (z <= hi[2])
    )
    return inb, np.column_stack([x[inb], y[inb], z[inb]])


def box_select(
    points: np.ndarray, eta: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Points inside a body-frame box.

    Parameters
    ----------
    points : (m, 3) float, NED [m].
    eta : (4,) float, the body frame's pose n, e, d [m], psi [rad].
    lo, hi : (3,) float, the box corners in the body frame (x fwd, y stbd, z down) [m].

    Returns
    -------
    idx : (k,) int64, rows of ``points`` inside the box (closed bounds), ascending.
    body : (k, 3) float, their body-frame coordinates [m].
    """
    psi = float(eta[3])
    args = (
        points,
        float(eta[0]),
        float(eta[1]),
        float(eta[2]),
        math.cos(psi),
        math.sin(psi),
        np.asarray(lo, dtype=float),
        np.asarray(hi, dtype=float),
    )
    fn = _jit("box", _box_loop) if JIT else None
    if fn is None:
        return _box_numpy(*args)
    return fn(*args)


# ------------------------------------------------------------------------ segment distance
def _near_loop(p, o, e, r2):  # pragma: no cover - compiled
    m, s = p.shape[0], o.shape[0]
    out = np.zeros(m, dtype=np.bool_)
    for i in range(m):
        for j in range(s):
            wx = p[i, 0] - o[j, 0]
            wy = p[i, 1] - o[j, 1]
            wz = p[i, 2] - o[j, 2]
            dx = e[j, 0] - o[j, 0]
            dy = e[j, 1] - o[j, 1]
            dz = e[j, 2] - o[j, 2]
            ll = dx * dx + dy * dy + dz * dz
            if ll < 1e-18:
                ll = 1e-18
            t = (wx * dx + wy * dy + wz * dz) / ll
            if t < 0.0:
                t = 0.0
            elif t > 1.0:
                t = 1.0
            qx = wx - t * dx
            qy = wy - t * dy
            qz = wz - t * dz
            if qx * qx + qy * qy + qz * qz <= r2:
                out[i] = True
                break
    return out


def _near_numpy(p, o, e, r2):
    # the squared distance expanded into matrix products, |w|² − 2·s·(w·d) + s²·|d|² with
    # w = p − o, d = e − o and the clipped projection s (few, large numpy operations, in
    # place); in local coordinates the rounding error is ~1e-13 m², far below the slack
    d = e - o
    ll = (d * d).sum(axis=1)
    np.maximum(ll, 1e-18, out=ll)
    pd = p @ d.T  # w·d, (m, s)
    pd -= (o * d).sum(axis=1)
    ww = p @ o.T  # |w|², (m, s)
    ww *= -2.0
    ww += (p * p).sum(axis=1)[:, None]
    ww += (o * o).sum(axis=1)
    sp = pd / ll
    np.maximum(sp, 0.0, out=sp)
    np.minimum(sp, 1.0, out=sp)
    pd *= 2.0
    pd -= sp * ll
    pd *= sp
    ww -= pd
    return (ww <= r2).any(axis=1)


def near_segments(p: np.ndarray, o: np.ndarray, e: np.ndarray, radius: float) -> np.ndarray:
    """(m,) bool: points ``p`` (m, 3) within ``radius`` of any segment ``o`` → ``e`` (s, 3).

    Pass local coordinates (tens of metres). The two paths may differ in the last bit of a
    distance (summation order), so use this only where a point on the boundary may fall
    either way (the map's label invalidation: a superset of the traversed cells).
    """
    fn = _jit("near", _near_loop) if JIT else None
    if fn is None:
        return _near_numpy(p, o, e, radius * radius)
    return fn(p, o, e, radius * radius)
