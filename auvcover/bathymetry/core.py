"""The :class:`Bathymetry` object: a seabed or structure in local NED coordinates."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._lazy import trimesh

__all__ = ["Bathymetry"]


@dataclass(frozen=True, eq=False)
class Bathymetry:
    """A prior map or true world, as a regular grid and/or a triangle mesh, in local NED.

    Coordinates are local: ``north = northing - origin[1]``, ``east = easting - origin[0]``,
    ``depth = -(elevation - origin[2])`` (depth positive down). Exports add the origin back.

    Attributes
    ----------
    source : str
        Path (or ``builtin:<name>``) the data came from.
    origin : (3,) float
        Local origin in the source CRS: easting, northing, elevation [m].
    crs : str or None
        Source CRS as WKT (from ``.prj`` / GeoTIFF) or ``"EPSG:n"``; ``None`` when unknown.
    north : (ny,) float or None
        Grid node northings, strictly ascending [m]. ``None`` for a pure mesh.
    east : (nx,) float or None
        Grid node eastings, strictly ascending [m].
    depth : (ny, nx) float or None
        Depth at the nodes [m], positive down; NaN is no data (land or unknown), never filled.
    mesh : trimesh.Trimesh or None
        Surface mesh, vertices (n, 3) as north, east, depth [m]. For a grid this is ``None``
        until :func:`auvcover.bathymetry.surface_mesh` builds one.
    """

    source: str
    origin: np.ndarray
    crs: str | None = None
    north: np.ndarray | None = None
    east: np.ndarray | None = None
    depth: np.ndarray | None = None
    mesh: trimesh.Trimesh | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def is_grid(self) -> bool:
        """True when the data is a regular grid (``north``, ``east``, ``depth`` set)."""
        return self.depth is not None

    @property
    def cell_size_m(self) -> float | None:
        """Grid spacing [m] (mean of both axes), ``None`` for a mesh."""
        if not self.is_grid:
            return None
        return float(0.5 * (np.mean(np.diff(self.north)) + np.mean(np.diff(self.east))))

    @property
    def depth_range_m(self) -> tuple[float, float]:
        """Shallowest and deepest depth of the data [m]."""
        if self.is_grid:
            return float(np.nanmin(self.depth)), float(np.nanmax(self.depth))
        z = self.mesh.vertices[:, 2]
        return float(z.min()), float(z.max())

    @property
    def bounds_ne(self) -> np.ndarray:
        """(2, 2) float: ``[[n_min, e_min], [n_max, e_max]]`` [m]."""
        if self.is_grid:
            return np.array([[self.north[0], self.east[0]], [self.north[-1], self.east[-1]]])
        return np.asarray(self.mesh.bounds[:, :2], dtype=float)
