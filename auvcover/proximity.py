"""Exact distance from the hull box to a triangle mesh, with the Flexible Collision Library.

Shared by the simulator's scoring (the true clearance of the hull to the true world) and by
the vehicle's safety filter (the nearest point of the prior it planned on): one
implementation of the box-to-mesh query, through ``python-fcl``'s bounding-volume hierarchy.

A fan of rays from the hull centre samples a surface only where a ray meets it. On a rough
or ridged face the nearest rock lies between rays, and the fan read the clearance too large:
over the dev breakwater runs, against this exact query at the same poses, by 0.04-0.06 m at
the median, 0.10-0.15 m at p90 and up to 0.35 m with the 256 rays of the scoring fan, and by
0.07 m (median) and 0.18 m (p90) with the 96 rays of the safety filter's prior fan
(docs/design.md). The query costs about 1 ms on a 150 000-face mesh, no more than the fan.
"""

from __future__ import annotations

import hashlib

import numpy as np

from .angles import yaw_rotation
from .errors import MissingExtraError

__all__ = ["MeshProximity", "box_excess", "box_gap", "mesh_proximity"]

#: built hierarchies by mesh content (a generated world's prior is its truth: one build
#: serves both, and the seeds of a sweep share a world's); the build is the cost, about
#: 22 µs a face (3.4 s for 150 000 faces), queries are ~1-3 ms
_CACHE: dict[bytes, MeshProximity] = {}
_CACHE_SIZE = 4


class MeshProximity:
    """Distances from an oriented box to a mesh (open or closed: its triangles).

    Parameters
    ----------
    vertices : (n, 3) float, NED [m].
    faces : (f, 3) int.

    The vertices are shifted to the mesh's lower corner (:attr:`offset`) first, as the ray
    caster does (:class:`auvcover.raycast.MeshRayCaster`): the hierarchy's bounding volumes
    then stay well conditioned for meshes of kilometres in projected coordinates.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray) -> None:
        try:
            import fcl
        except ImportError:
            raise MissingExtraError(
                "exact hull clearance needs python-fcl", hint="pip install python-fcl"
            ) from None
        self._fcl = fcl
        v = np.asarray(vertices, dtype=float)
        #: the shift applied before building the hierarchy (n, e, d) [m]
        self.offset = v.min(axis=0) if len(v) else np.zeros(3)
        model = fcl.BVHModel()
        f = np.asarray(faces, dtype=np.int64)
        model.beginModel(len(v), len(f))
        model.addSubModel(v - self.offset, f)
        model.endModel()
        self._mesh = fcl.CollisionObject(model, fcl.Transform())
        self._boxes: dict[tuple[float, float, float], object] = {}
        self._point: object = None

    def _box(self, half: np.ndarray, position: np.ndarray, yaw: float) -> object:
        key = (float(half[0]), float(half[1]), float(half[2]))
        shape = self._boxes.get(key)
        if shape is None:
            shape = self._boxes[key] = self._fcl.Box(*(2.0 * np.asarray(key)))
        pos = np.asarray(position, dtype=float) - self.offset
        return self._fcl.CollisionObject(shape, self._fcl.Transform(yaw_rotation(yaw), pos))

    def box_distance(
        self, position: np.ndarray, yaw: float, half: np.ndarray
    ) -> tuple[float, np.ndarray | None]:
        """Distance [m] from the box of half sizes ``half`` (body axes, yawed by ``yaw``,
        centred at ``position`` NED) to the mesh, and the mesh's nearest point (NED).

        Returns ``(d, point)`` with ``d > 0`` when apart; ``(0.0, None)`` when the box
        touches or cuts the mesh (the query gives no depth then: ask the ray fan for it).
        """
        box = self._box(np.asarray(half, dtype=float), position, yaw)
        req = self._fcl.DistanceRequest(enable_nearest_points=True)
        res = self._fcl.DistanceResult()
        d = float(self._fcl.distance(box, self._mesh, req, res))
        if d <= 0.0:
            return 0.0, None
        # the pair's order and frames are the library's: the mesh's point is the one whose
        # distance from the box is the distance found
        p = [np.asarray(q, dtype=float) for q in res.nearest_points]
        body = [yaw_rotation(yaw).T @ (q + self.offset - position) for q in p]
        off = [abs(float(box_gap(b, half)[0]) - d) for b in body]
        return d, p[int(np.argmin(off))] + self.offset

    def nearest_points(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distances [m] (k,) of ``points`` (k, 3) NED to the mesh and the mesh's nearest
        points (k, 3); 0 and the point itself for a point on the surface."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3) - self.offset
        fcl = self._fcl
        if self._point is None:
            self._point = fcl.CollisionObject(fcl.Sphere(0.0), fcl.Transform())
        dist = np.zeros(len(pts))
        near = pts.copy()
        for i, p in enumerate(pts):
            self._point.setTranslation(p)
            req = fcl.DistanceRequest(enable_nearest_points=True)
            res = fcl.DistanceResult()
            d = float(fcl.distance(self._point, self._mesh, req, res))
            if d <= 1e-9:
                continue
            # the pair's order and frames are the library's (the sphere's point comes in its
            # own frame): the mesh's point is the one at the distance found from ``p``
            a, b = (np.asarray(q, dtype=float) for q in res.nearest_points)
            da, db = abs(np.linalg.norm(a - p) - d), abs(np.linalg.norm(b - p) - d)
            dist[i], near[i] = d, (a if da <= db else b)
        return dist, near + self.offset


def mesh_proximity(vertices: np.ndarray, faces: np.ndarray) -> MeshProximity:
    """A :class:`MeshProximity` for this mesh, built once per content (a small cache)."""
    v = np.ascontiguousarray(vertices, dtype=float)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    h = hashlib.blake2b(digest_size=16)
    h.update(np.asarray(v.shape, dtype=np.int64).tobytes())
    h.update(v.tobytes())
    h.update(f.tobytes())
    key = h.digest()
    hit = _CACHE.pop(key, None)
    if hit is None:
        hit = MeshProximity(v, f)
    _CACHE[key] = hit  # the most recent last
    while len(_CACHE) > _CACHE_SIZE:
        del _CACHE[next(iter(_CACHE))]
    return hit


def box_excess(body: np.ndarray, half: np.ndarray) -> np.ndarray:
    """(k, 3) how far [m] each point (k, 3) in the box's own axes lies beyond the centred
    box of half sizes ``half`` ((3,) or per point (k, 3)) along each axis; 0 within it."""
    return np.maximum(np.abs(np.atleast_2d(body)) - half, 0.0)


def box_gap(body: np.ndarray, half: np.ndarray) -> np.ndarray:
    """(k,) signed distance [m] of points (k, 3) in the box's own axes from the centred box
    of half sizes ``half`` ((3,) or per point (k, 3)): outside, the Euclidean distance to
    its surface; inside, minus the depth below its nearest face.

    The one point-to-hull-box distance of the package: the scoring clearance's contact
    depth (:meth:`auvcover.sim.world.World.hull_clearance`), the safety filter's gaps and
    the evidence's nearest points (:mod:`auvcover.control.safety`,
    :mod:`auvcover.online.evidence`), the report's stand-off (:mod:`auvcover.report.standoff`)
    and the nearest point of an fcl query here."""
    a = np.abs(np.atleast_2d(body))
    outside = np.linalg.norm(np.maximum(a - half, 0.0), axis=1)
    inside = np.all(a < half, axis=1)
    return np.where(inside, -np.min(half - a, axis=1), outside)
