"""3D standoff and hull clearance against the true world, per telemetry sample.

The paper's distance (``true_distance_m`` of the log) is horizontal, at the vehicle's depth:
the nearest return of a ray fan in the following plane. Over a flank that is closer below
the vehicle than the wall ahead, the camera's real standoff is smaller. This module measures:

standoff (3D)
    distance from the camera mount (``camera.mount_x_m`` ahead of the vehicle origin, on
    its heading) to the nearest point of the true world mesh;
hull clearance (3D)
    distance from the hull box (length × width × height of the log's vehicle, centred on
    the origin, aligned with the heading) to the world, ≤ 0 when the world cuts into it.

Nearest points are exact point–triangle distances (``trimesh.triangles.closest_point``) to the
``_CANDIDATES`` triangles whose centroids are nearest (one scipy ``cKDTree`` query for all
samples) of the world subdivided to edges ≤ ``_MAX_EDGE_M`` (or twice the median edge of
a coarser mesh): a triangle containing the true foot point has its centroid within 0.6 m
of it, so a missed foot point is off tangentially and the error is second order
(≤ 0.6² / 2d; measured ≤ 1 mm against trimesh's exact rtree query on the seamount and the
pool, tests/report/test_standoff.py). The hull clearance alternates
projections between the box and the surface (box point nearest the surface point, surface
point nearest that box point, ``_HULL_ITERATIONS`` times): exact for a plane and for a wall
parallel to a hull face, a distance to a real surface point (an upper bound) otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from ..proximity import box_gap

__all__ = ["SurfaceIndex", "standoff_3d", "hull_clearance_3d"]

#: faces are split until no edge is longer [m] (bounds the centroid-to-foot-point offset)
_MAX_EDGE_M = 1.0
#: the 1 m split is skipped beyond this many triangles
_MAX_TRIANGLES = 2_000_000
#: nearest centroids whose triangles are tested exactly
_CANDIDATES = 6
#: box ↔ surface projection rounds of the hull clearance
_HULL_ITERATIONS = 2


@dataclass(frozen=True, eq=False)
class SurfaceIndex:
    """Nearest-point queries against a triangle mesh (NED [m]).

    triangles : (m, 3, 3) the mesh's triangles after subdivision to ≤ ``_MAX_EDGE_M``.
    tree : cKDTree of their centroids.
    """

    triangles: np.ndarray
    tree: cKDTree

    @classmethod
    def of(cls, mesh: trimesh.Trimesh) -> SurfaceIndex:
        tri = np.asarray(mesh.triangles, dtype=float)
        edge = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)
        # split to 1 m unless that makes more than _MAX_TRIANGLES (a coarse grid world,
        # Medes' 10 m cells: ×100): then to twice the median edge, which the candidates
        # still cover on a regular grid
        limit = _MAX_EDGE_M
        if float(np.sum(np.ceil(edge / _MAX_EDGE_M) ** 2)) > _MAX_TRIANGLES:
            limit = max(_MAX_EDGE_M, 2.0 * float(np.median(edge)))
        long = edge > limit
        if long.any():
            # a triangle soup is all a nearest-point query needs: split only the long ones
            v, f = trimesh.remesh.subdivide_to_size(
                tri[long].reshape(-1, 3),
                np.arange(3 * int(long.sum())).reshape(-1, 3),
                max_edge=limit,
                max_iter=12,
            )
            tri = np.concatenate([tri[~long], np.asarray(v, dtype=float)[np.asarray(f)]])
        return cls(triangles=tri, tree=cKDTree(tri.mean(axis=1)))

    def nearest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Nearest surface points of ``points`` (n, 3) [m]: distances (n,) and points (n, 3).

        Non-finite rows give NaN.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        dist = np.full(len(p), np.nan)
        close = np.full(p.shape, np.nan)
        ok = np.isfinite(p).all(axis=1)
        if not ok.any():
            return dist, close
        q = p[ok]
        k = min(_CANDIDATES, len(self.triangles))
        _, idx = self.tree.query(q, k=k)
        idx = np.asarray(idx).reshape(len(q), k)
        cand = trimesh.triangles.closest_point(
            self.triangles[idx.ravel()], np.repeat(q, k, axis=0)
        ).reshape(len(q), k, 3)
        d = np.linalg.norm(cand - q[:, None, :], axis=2)
        best = np.argmin(d, axis=1)
        rows = np.arange(len(q))
        dist[ok] = d[rows, best]
        close[ok] = cand[rows, best]
        return dist, close


#: exact values every this many samples; the rest interpolated, exact where they could be
#: the minimum
_STRIDE = 4


def _sparse(fn, pose: np.ndarray, radius_m: float) -> np.ndarray:
    """``fn(pose) -> (n,)`` evaluated exactly every ``_STRIDE`` samples and linearly
    interpolated between, then exactly again wherever the value could be below the smallest
    exact one: a sample's value is at least its neighbours' minus the motion between them
    (track plus ``radius_m`` × |Δψ|: ``fn`` is 1-Lipschitz in it), so the minimum is exact
    and every other value within that motion (~0.2 m at 5 Hz and 0.3 m/s; in practice mm).
    """
    p = np.asarray(pose, dtype=float).reshape(-1, 4)
    out = np.full(len(p), np.nan)
    ok = np.flatnonzero(np.isfinite(p).all(axis=1))
    if not len(ok):
        return out
    q = p[ok]
    n = len(q)
    if n <= 2 * _STRIDE:
        out[ok] = fn(q)
        return out
    step = np.linalg.norm(np.diff(q[:, :3], axis=0), axis=1) + radius_m * np.abs(
        np.angle(np.exp(1j * np.diff(q[:, 3])))
    )
    s = np.concatenate([[0.0], np.cumsum(step)])
    at = np.unique(np.append(np.arange(0, n, _STRIDE), n - 1))
    v_at = fn(q[at])
    i = np.arange(n)
    val = np.interp(i, at, v_at)
    right = np.clip(np.searchsorted(at, i), 0, len(at) - 1)
    left = np.clip(right - 1, 0, len(at) - 1)
    lower = np.maximum(v_at[left] - np.abs(s - s[at[left]]), v_at[right] - np.abs(s[at[right]] - s))
    redo = np.flatnonzero(lower < v_at.min())
    redo = redo[~np.isin(redo, at)]
    if len(redo):
        val[redo] = fn(q[redo])
    val[at] = v_at
    out[ok] = val
    return out


def _mount_points(pose: np.ndarray, mount_x_m: float) -> np.ndarray:
    p = np.asarray(pose, dtype=float)
    return p[:, :3] + mount_x_m * np.column_stack(
        [np.cos(p[:, 3]), np.sin(p[:, 3]), np.zeros(len(p))]
    )


def standoff_3d(index: SurfaceIndex, pose: np.ndarray, mount_x_m: float) -> np.ndarray:
    """(n,) 3D distance [m] from the mount ``mount_x_m`` ahead of each pose (n, 4) (north,
    east, depth [m], yaw [rad]) to the nearest world point (:func:`_sparse`); NaN for a
    non-finite pose."""
    return _sparse(lambda q: index.nearest(_mount_points(q, mount_x_m))[0], pose, abs(mount_x_m))


def _to_body(world: np.ndarray, pose: np.ndarray) -> np.ndarray:
    c, s = np.cos(pose[:, 3]), np.sin(pose[:, 3])
    d = world - pose[:, :3]
    return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]])


def _to_world(body: np.ndarray, pose: np.ndarray) -> np.ndarray:
    c, s = np.cos(pose[:, 3]), np.sin(pose[:, 3])
    return pose[:, :3] + np.column_stack(
        [c * body[:, 0] - s * body[:, 1], s * body[:, 0] + c * body[:, 1], body[:, 2]]
    )


def hull_clearance_3d(
    index: SurfaceIndex, pose: np.ndarray, size_m: tuple[float, float, float]
) -> np.ndarray:
    """(n,) clearance [m] of the hull box ``size_m`` (length, width, height) at each pose
    (n, 4) to the world (module docstring, :func:`_sparse`); NaN for a non-finite pose."""
    half = 0.5 * np.asarray(size_m, dtype=float)

    def exact(p: np.ndarray) -> np.ndarray:
        _, surf = index.nearest(p[:, :3])
        best = box_gap(_to_body(surf, p), half)
        for _ in range(_HULL_ITERATIONS):
            box_pt = np.clip(_to_body(surf, p), -half, half)
            _, surf = index.nearest(_to_world(box_pt, p))
            best = np.minimum(best, box_gap(_to_body(surf, p), half))
        return best

    return _sparse(exact, pose, float(np.linalg.norm(half)))
