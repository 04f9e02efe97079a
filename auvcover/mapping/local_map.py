"""The probabilistic local map: OctoMap fed with sonar beams (paper §3.1).

- **Insertion.** Beams are buffered and inserted into an ``octomap.OcTree`` in sub-sectors
  of about ``subsector_deg`` as they complete (a sub-sector also ends where the sweep turns
  back, the plane changes, or a multibeam ping ends). Each beam is placed with the
  navigation pose at its own firing time (motion correction; ``per_beam_pose: false`` uses
  the pose of the sub-sector's last beam for all of them, as a scan inserted in one piece
  would). A return marks free cells along the beam and an occupied cell at its end; a beam
  without return clears free space up to the maximum range (``insertPointCloud`` with
  ``maxrange``). OctoMap's hit/miss probabilities and clamping filter noise and outliers.
- **Index.** ``extractPointCloud`` walks the whole tree, far too slow per step. The map
  keeps its own index of candidate cells (every cell a return ever ended in, with the time
  of its newest return) and caches their occupancy. A cached label is refreshed from the
  tree (``getLabels``) only when it may have changed: the cell was hit again, or it was
  occupied and a beam inserted since the last query passed within half a cell diagonal of
  its centre (a superset of the cells the ray traversal touched), or it was not part of the
  last query. Queries are therefore exact and cost a few tens of microseconds.
- **Local.** Each time the vehicle has moved ``prune_distance_m``, index entries farther
  than ``local_radius_m`` (and entries known to be free) are dropped. The tree itself is
  bounded in time: every ``window_s`` a fresh tree starts receiving the beams alongside the
  current one, and one window later it replaces it, so the map always holds the last one to
  three windows of beams and memory stays flat on long missions. (Deleting far subtrees
  with ``OcTree.deleteNode`` would be the obvious alternative, but in octomap-python 1.10 it
  leaks the deleted nodes, ~0.7 kB per call, measured; dropping a whole tree frees them.)
"""

from __future__ import annotations

import math
from os import PathLike

import numpy as np
import octomap

from ..errors import OutputError
from ..fileio import atomic_path
from ..sim.sonar import SonarBatch
from .config import MappingConfig

__all__ = ["LocalMap"]

_SEG_CAP = 8192  # beams kept for label invalidation before the cache is simply dropped


def _near_segments(p: np.ndarray, o: np.ndarray, e: np.ndarray, radius: float) -> np.ndarray:
    """(m,) bool: points ``p`` (m, 3) within ``radius`` of any segment ``o``→``e`` (s, 3)."""
    d = e - o
    ll = np.maximum(np.einsum("ij,ij->i", d, d), 1e-18)
    w = p[:, None, :] - o[None, :, :]
    s = np.clip(np.einsum("msk,sk->ms", w, d) / ll, 0.0, 1.0)
    q = w - s[:, :, None] * d[None, :, :]
    return (np.einsum("msk,msk->ms", q, q) <= radius * radius).any(axis=1)


class LocalMap:
    """OctoMap local map with per-beam motion correction and a fast occupied-cell query.

    Parameters
    ----------
    cfg : MappingConfig
        Resolution, sensor model probabilities, sub-sector size, local radius.
    max_range_m : float
        The sonar's maximum range [m]; beams without return clear free space this far.
    """

    def __init__(self, cfg: MappingConfig, max_range_m: float) -> None:
        self.cfg = cfg
        self.max_range = float(max_range_m)
        self.res = cfg.resolution_m
        self._sub_rad = math.radians(cfg.subsector_deg) - 1e-9
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget everything: an empty tree and index."""
        self.tree = self._new_tree()
        self._next_tree: octomap.OcTree | None = None
        self._phase_t0: float | None = None
        self.tree_swaps = 0
        self._pend: list[tuple[SonarBatch, int, int]] = []
        self._pend_n = 0
        self._pend_plane = ""
        self._b0 = self._b_last = self._dir = 0.0
        self._mount = np.zeros(3)
        cap = 1024
        self._n = 0
        # candidate index: cell key (integer triple) → slot in the arrays below
        self._slot: dict[tuple[int, int, int], int] = {}
        self._keys = np.empty((cap, 3), dtype=np.int64)
        self._centres = np.empty((cap, 3))
        self._times = np.empty(cap)
        self._occ = np.zeros(cap, dtype=bool)
        self._qseq = np.full(cap, -1, dtype=np.int64)
        self._q = 0
        # beams since the last query, as flat (ox, oy, oz, ex, ey, ez) floats
        self._seg_buf: list[float] = []
        self._pos: tuple[float, float, float] | None = None
        self._prune_pos: tuple[float, float, float] | None = None
        self.beams_inserted = 0
        self.subsectors_inserted = 0

    def _new_tree(self) -> octomap.OcTree:
        cfg = self.cfg
        tree = octomap.OcTree(self.res)
        tree.setProbHit(cfg.prob_hit)
        tree.setProbMiss(cfg.prob_miss)
        tree.setClampingThresMin(cfg.clamp_min)
        tree.setClampingThresMax(cfg.clamp_max)
        return tree

    def _roll_window(self, t: float) -> None:
        """Start a fresh tree every window, and make it the map one window later."""
        if self._phase_t0 is None:
            self._phase_t0 = t
        if t - self._phase_t0 < self.cfg.window_s:
            return
        self._phase_t0 = t
        if self._next_tree is None:
            self._next_tree = self._new_tree()
        else:
            self.tree, self._next_tree = self._next_tree, None
            self.tree_swaps += 1
            self._q += 1  # every cached label is stale: the next query asks the new tree

    # ------------------------------------------------------------------ insertion
    def insert(self, batch: SonarBatch) -> None:
        """Buffer a step's beams and insert every completed sub-sector.

        Parameters
        ----------
        batch : SonarBatch
            Beams in firing order; their ``est_pose`` places them in the map.
        """
        k = len(batch)
        if k == 0:
            return
        if self._pend and batch.plane != self._pend_plane:
            self.flush()
        self._pend_plane = batch.plane
        self._mount = batch.mount_m
        sub = self._sub_rad
        start = 0
        for i, bi in enumerate(batch.bearing_rad.tolist()):
            if self._pend_n:
                step = bi - self._b_last
                if abs(bi - self._b0) >= sub or step * self._dir < 0.0 or step == 0.0:
                    if i > start:
                        self._pend.append((batch, start, i))
                    self.flush()
                    start = i
            if self._pend_n == 0:
                self._b0 = bi
                self._dir = 0.0
            elif self._dir == 0.0:
                self._dir = 1.0 if bi > self._b_last else -1.0
            self._b_last = bi
            self._pend_n += 1
        self._pend.append((batch, start, k))
        if k > 1 and batch.t[0] == batch.t[-1]:
            # a multibeam ping: nothing later belongs to its last sub-sector
            self.flush()

    def flush(self) -> None:
        """Insert the buffered, incomplete sub-sector now."""
        pend = self._pend
        if not pend:
            return
        if len(pend) == 1:
            bt, i, j = pend[0]
            parts = (bt.t[i:j], bt.bearing_rad[i:j], bt.range_m[i:j], bt.est_pose[i:j])
        else:
            parts = tuple(
                np.concatenate([getattr(bt, name)[i:j] for bt, i, j in pend])
                for name in ("t", "bearing_rad", "range_m", "est_pose")
            )
        self._pend = []
        self._pend_n = 0
        self._insert(*parts, self._pend_plane)

    def _insert(
        self, t: np.ndarray, bearing: np.ndarray, r: np.ndarray, pose: np.ndarray, plane: str
    ) -> None:
        # a sub-sector holds a handful of beams: plain floats beat small-array numpy here
        k = len(t)
        poses = pose.tolist()
        if not self.cfg.per_beam_pose:
            poses = [poses[-1]] * k
        mx, my, mz = (float(x) for x in self._mount)
        res = self.res
        max_r = self.max_range
        beyond = max_r + res  # misses end just beyond maxrange: OctoMap only clears
        horizontal = plane == "horizontal"
        margin = self.cfg.free_margin_m
        self._roll_window(float(t[-1]))
        trees = (self.tree,) if self._next_tree is None else (self.tree, self._next_tree)
        slot_of = self._slot
        seg: list[float] = []
        shared = k > 1 and all(q == poses[0] for q in poses)
        ends_shared = []
        for q, b, rj, tj in zip(poses, bearing.tolist(), r.tolist(), t.tolist(), strict=True):
            c, s = math.cos(q[3]), math.sin(q[3])
            ox = q[0] + c * mx - s * my
            oy = q[1] + s * mx + c * my
            oz = q[2] + mz
            cb, sb = math.cos(b), math.sin(b)
            if horizontal:
                ax, ay, az = c * cb - s * sb, s * cb + c * sb, 0.0
            else:
                ax, ay, az = cb * c, cb * s, sb
            hit = rj == rj  # not NaN
            reach = rj if hit else beyond
            end = (ox + ax * reach, oy + ay * reach, oz + az * reach)
            if hit and margin > 0.0:
                # free space up to `margin` short of the return (the end lies beyond that
                # maxrange, so OctoMap only clears), then the return itself
                pe, po = np.array([end]), np.array([ox, oy, oz])
                for tree in trees:
                    if reach > margin:
                        tree.insertPointCloud(pe, po, maxrange=reach - margin, lazy_eval=True)
                    tree.updateNode(pe[0], True, lazy_eval=True)
            elif shared:
                ends_shared.append(end)
            else:
                pe, po = np.array([end]), np.array([ox, oy, oz])
                for tree in trees:
                    tree.insertPointCloud(pe, po, maxrange=max_r, lazy_eval=True)
            if hit:
                seg += (ox, oy, oz, *end)
                key = (math.floor(end[0] / res), math.floor(end[1] / res), math.floor(end[2] / res))
                slot = slot_of.get(key)
                if slot is None:
                    slot = self._add(key)
                if tj > self._times[slot]:
                    self._times[slot] = tj
                self._qseq[slot] = -1
            else:
                seg += (ox, oy, oz, ox + ax * max_r, oy + ay * max_r, oz + az * max_r)
        if ends_shared:
            q = poses[0]
            c, s = math.cos(q[3]), math.sin(q[3])
            origin = np.array([q[0] + c * mx - s * my, q[1] + s * mx + c * my, q[2] + mz])
            pe = np.array(ends_shared)
            for tree in trees:
                tree.insertPointCloud(pe, origin, maxrange=max_r, lazy_eval=True)
        self.beams_inserted += k
        self.subsectors_inserted += 1
        self._seg_buf += seg
        if len(self._seg_buf) > 6 * _SEG_CAP:
            self._drop_segments()
        q = poses[-1]
        self._pos = (q[0], q[1], q[2])
        if self._prune_pos is None:
            self._prune_pos = self._pos
        elif math.dist(self._pos, self._prune_pos) >= self.cfg.prune_distance_m:
            self.prune()

    def _add(self, key: tuple[int, int, int]) -> int:
        n = self._n
        if n == len(self._times):
            cap = 2 * n
            self._keys = np.resize(self._keys, (cap, 3))
            self._centres = np.resize(self._centres, (cap, 3))
            self._times = np.resize(self._times, cap)
            self._occ = np.resize(self._occ, cap)
            self._qseq = np.resize(self._qseq, cap)
        res = self.res
        self._keys[n] = key
        self._centres[n] = ((key[0] + 0.5) * res, (key[1] + 0.5) * res, (key[2] + 0.5) * res)
        self._times[n] = -math.inf
        self._occ[n] = False
        self._qseq[n] = -1
        self._slot[key] = n
        self._n = n + 1
        return n

    def _drop_segments(self) -> None:
        # every cached label becomes stale (refreshed from the tree on its next query)
        self._seg_buf = []
        self._q += 1

    # ------------------------------------------------------------------ locality
    def prune(self) -> None:
        """Drop index entries beyond ``local_radius_m`` of the vehicle and known-free ones."""
        if self._pos is None:
            return
        pos = np.array(self._pos)
        radius = self.cfg.local_radius_m
        n = self._n
        c = self._centres[:n]
        far = np.einsum("ij,ij->i", c - pos, c - pos) > radius * radius
        known_free = ~self._occ[:n] & (self._qseq[:n] >= 0)
        keep = np.flatnonzero(~(far | known_free))
        m = len(keep)
        for name in ("_keys", "_centres", "_times", "_occ", "_qseq"):
            arr = getattr(self, name)
            arr[:m] = arr[keep]
        self._n = m
        self._slot = dict(zip(map(tuple, self._keys[:m].tolist()), range(m), strict=True))
        self._prune_pos = self._pos

    # ------------------------------------------------------------------ queries
    def _refresh(self, idx: np.ndarray) -> None:
        if idx.size:
            self._occ[idx] = self.tree.getLabels(self._centres[idx]) == 1

    def occupied_points(self) -> np.ndarray:
        """Centres of all occupied (p > 0.5) cells of the local map.

        Returns
        -------
        (n, 3) float
            NED [m]. Asks the tree about every candidate (milliseconds); for logging and
            export, not for the control loop.
        """
        idx = np.arange(self._n)
        self._refresh(idx)
        self._qseq[idx] = self._q
        return self._centres[idx[self._occ[idx]]].copy()

    def cells_in_box(
        self, eta: np.ndarray, lo: np.ndarray, hi: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Occupied cells inside a body-frame box, with the time of their newest return.

        Parameters
        ----------
        eta : (4,) float
            Vehicle pose estimate n, e, d [m], psi [rad] defining the body frame.
        lo, hi : (3,) float
            Box corners in the body frame (x fwd, y stbd, z down) [m].

        Returns
        -------
        points : (n, 3) float
            Cell centres in the body frame [m].
        t : (n,) float
            Time of the newest return that ended in each cell [s].
        """
        n = self._n
        c = self._centres[:n]
        psi = float(eta[3])
        cs, sn = math.cos(psi), math.sin(psi)
        rt = np.array([[cs, -sn, 0.0], [sn, cs, 0.0], [0.0, 0.0, 1.0]])
        body = (c - np.asarray(eta[:3], dtype=float)) @ rt
        inb = np.flatnonzero(((body >= lo) & (body <= hi)).all(axis=1))
        last = self._q
        if inb.size:
            fresh = self._qseq[inb] == last
            need = ~fresh
            check = np.flatnonzero(fresh & self._occ[inb])
            if check.size and self._seg_buf:
                seg = np.array(self._seg_buf).reshape(-1, 6)
                radius = self.res * (0.5 * math.sqrt(3.0) + 1e-3)
                need[check[_near_segments(c[inb[check]], seg[:, :3], seg[:, 3:], radius)]] = True
            self._refresh(inb[need])
            self._qseq[inb] = last + 1
        self._q = last + 1
        self._seg_buf = []
        sel = inb[self._occ[inb]]
        return body[sel], self._times[sel].copy()

    def points_in_box(self, eta: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Occupied cells inside the body-frame box [lo, hi] at pose ``eta``.

        Returns
        -------
        (n, 3) float
            Body-frame coordinates [m] of the cell centres.
        """
        return self.cells_in_box(eta, lo, hi)[0]

    # ------------------------------------------------------------------ export
    def write_bt(self, path: str | PathLike[str]) -> None:
        """Write the map as an OctoMap binary ``.bt`` (octovis, ROS ``octomap_server``)."""
        self.flush()
        self.tree.updateInnerOccupancy()
        with atomic_path(path) as tmp:
            if not self.tree.writeBinary(str(tmp).encode()):
                raise OutputError("OctoMap could not write the map", where=str(path))

    def stats(self) -> dict[str, int]:
        """Sizes for benchmarks and logs: candidates, tree nodes, tree swaps, beams inserted."""
        return {
            "candidates": self._n,
            "tree_nodes": int(self.tree.calcNumNodes()),
            "tree_swaps": self.tree_swaps,
            "beams_inserted": self.beams_inserted,
        }
