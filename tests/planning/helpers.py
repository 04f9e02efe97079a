"""Synthetic priors for the planning tests (local NED grids)."""

from __future__ import annotations

import numpy as np

from auvcover.bathymetry.core import Bathymetry


def grid(depth_fn, half_m: float = 60.0, cell_m: float = 0.5) -> Bathymetry:
    """A square grid centred on the origin with depth ``depth_fn(N, E)`` [m]."""
    n = np.arange(-half_m, half_m + 1e-9, cell_m)
    e = np.arange(-half_m, half_m + 1e-9, cell_m)
    N, E = np.meshgrid(n, e, indexing="ij")
    return Bathymetry(source="test", origin=np.zeros(3), north=n, east=e, depth=depth_fn(N, E))


def cone(summit_m: float = 28.0, base_m: float = 40.0, radius_m: float = 45.0, **kw) -> Bathymetry:
    """A cone seamount: depth grows linearly with the radius, flat base beyond ``radius_m``."""
    slope = (base_m - summit_m) / radius_m
    return grid(lambda N, E: np.minimum(summit_m + slope * np.hypot(N, E), base_m), **kw)


def signed_area_ne(path: np.ndarray) -> float:
    """Shoelace area with (north, east) as (x, y): negative = counter-clockwise on a map."""
    x, y = path[:, 0], path[:, 1]
    return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


def random_terrain(seed: int, n_bumps: int = 6) -> Bathymetry:
    """Seeded Gaussian bumps rising from a 40 m plain, kept clear of the grid edges."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-35, 35, size=(n_bumps, 2))
    heights = rng.uniform(6, 14, size=n_bumps)
    widths = rng.uniform(5, 10, size=n_bumps)

    def depth(N, E):
        up = np.zeros_like(N)
        for (cn, ce), h, w in zip(centres, heights, widths, strict=True):
            up += h * np.exp(-((N - cn) ** 2 + (E - ce) ** 2) / (2 * w**2))
        return 40.0 - up

    return grid(depth, half_m=60.0, cell_m=1.0)


def islands(seed: int) -> Bathymetry:
    """Nine narrow seeded bumps on a jittered 30 m lattice: separate islands at 37 m."""
    rng = np.random.default_rng(seed)
    lattice = np.array([(n, e) for n in (-30.0, 0.0, 30.0) for e in (-30.0, 0.0, 30.0)])
    centres = lattice + rng.uniform(-6, 6, size=lattice.shape)
    heights = rng.uniform(6, 14, size=len(centres))
    widths = rng.uniform(2.5, 4.0, size=len(centres))

    def depth(N, E):
        up = np.zeros_like(N)
        for (cn, ce), h, w in zip(centres, heights, widths, strict=True):
            up += h * np.exp(-((N - cn) ** 2 + (E - ce) ** 2) / (2 * w**2))
        return 40.0 - up

    return grid(depth, half_m=60.0, cell_m=1.0)
