"""The inaccurate prior: a degraded copy of the true world (paper §5: planning uses a
low-resolution, possibly wrong map; the follower reacts to the real structure)."""

from __future__ import annotations

import numpy as np

from .._lazy import trimesh
from .config import PriorConfig
from .core import Bathymetry
from .query import bilinear_depth

__all__ = ["coarsen_grid", "cluster_vertices", "degrade"]


def coarsen_grid(
    north: np.ndarray, east: np.ndarray, depth: np.ndarray, cell_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Resample a grid to ``cell_m`` cells: centred box average about one new cell wide
    (odd number of old cells), then bilinear sampling at the new nodes.

    No-data is never filled: a new node next to a hole is NaN.

    Returns
    -------
    north : (my,) float, east : (mx,) float, depth : (my, mx) float
    """
    from scipy.ndimage import uniform_filter  # deferred: ~0.6 s to import

    step = float(np.mean(np.diff(north)) + np.mean(np.diff(east))) / 2
    # an odd window, so that the average is centred on the node (an even one shifts it)
    k = 2 * int(round(0.5 * cell_m / step)) + 1
    valid = np.isfinite(depth)
    total = uniform_filter(np.where(valid, depth, 0.0), k, mode="nearest")
    weight = uniform_filter(valid.astype(float), k, mode="nearest")
    with np.errstate(invalid="ignore", divide="ignore"):
        smooth = np.where(valid, total / weight, np.nan)
    new_n = np.arange(north[0], north[-1] + 1e-9 * cell_m, cell_m)
    new_e = np.arange(east[0], east[-1] + 1e-9 * cell_m, cell_m)
    gn, ge = np.meshgrid(new_n, new_e, indexing="ij")
    return new_n, new_e, bilinear_depth(north, east, smooth, gn, ge)


def cluster_vertices(mesh: trimesh.Trimesh, cell_m: float) -> trimesh.Trimesh:
    """Vertex clustering on a ``cell_m`` lattice: one vertex (the mean) per occupied cell."""
    v = np.asarray(mesh.vertices)
    key = np.floor(v / cell_m).astype(np.int64)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    new_v = np.zeros((counts.size, 3))
    np.add.at(new_v, inverse, v)
    new_v /= counts[:, None]
    faces = inverse[np.asarray(mesh.faces)]
    ok = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    out = trimesh.Trimesh(new_v, faces[ok], process=False)
    out.update_faces(out.unique_faces())
    out.remove_unreferenced_vertices()
    return out


def degrade(b: Bathymetry, prior: PriorConfig, rng: np.random.Generator) -> Bathymetry:
    """A degraded copy of ``b`` to plan on: coarsened, shifted and noisy as ``prior`` says.

    Grid: box-averaged and resampled to ``coarsen_m`` cells (when coarser than the grid),
    shifted by the offsets, Gaussian noise of std ``noise_m`` added to each node's depth.
    Mesh: vertices clustered on a ``coarsen_m`` lattice, shifted, and moved along their vertex
    normals by Gaussian noise of std ``noise_m``. ``rng`` is used only when ``noise_m > 0``.
    """
    notes = list(b.notes)
    offset = np.array([prior.offset_n_m, prior.offset_e_m, prior.offset_d_m], dtype=float)
    if b.is_grid:
        north, east, depth = b.north, b.east, b.depth
        cell = b.cell_size_m
        if prior.coarsen_m > 0 and prior.coarsen_m > cell:
            north, east, depth = coarsen_grid(north, east, depth, prior.coarsen_m)
            notes.append(f"prior: resampled from {cell:g} m to {prior.coarsen_m:g} m cells")
        depth = np.array(depth, dtype=float)
        if prior.noise_m > 0:
            depth = depth + rng.normal(0.0, prior.noise_m, depth.shape)
            notes.append(f"prior: Gaussian depth noise, std {prior.noise_m:g} m")
        if np.any(offset):
            notes.append("prior: shifted by north {:g} m, east {:g} m, down {:g} m".format(*offset))
        return Bathymetry(
            source=b.source,
            origin=b.origin.copy(),
            crs=b.crs,
            north=north + offset[0],
            east=east + offset[1],
            depth=depth + offset[2],
            notes=tuple(notes),
        )
    mesh = b.mesh.copy()
    if prior.coarsen_m > 0:
        before = len(mesh.vertices)
        mesh = cluster_vertices(mesh, prior.coarsen_m)
        notes.append(
            f"prior: vertices clustered on {prior.coarsen_m:g} m cells "
            f"({before} → {len(mesh.vertices)})"
        )
    v = np.array(mesh.vertices, dtype=float)
    if prior.noise_m > 0:
        v += mesh.vertex_normals * rng.normal(0.0, prior.noise_m, (v.shape[0], 1))
        notes.append(f"prior: Gaussian surface noise along normals, std {prior.noise_m:g} m")
    if np.any(offset):
        notes.append("prior: shifted by north {:g} m, east {:g} m, down {:g} m".format(*offset))
    out = trimesh.Trimesh(v + offset, np.asarray(mesh.faces), process=False)
    return Bathymetry(
        source=b.source, origin=b.origin.copy(), crs=b.crs, mesh=out, notes=tuple(notes)
    )
