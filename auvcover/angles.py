"""Angle and direction helpers shared by the simulator, the controllers and the safety
filter (SI: radians)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["wrap_angle", "sphere_directions", "yaw_rotation"]


def wrap_angle(a: float) -> float:
    """Angle [rad] wrapped to ``[-π, π)``."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def sphere_directions(n: int) -> np.ndarray:
    """Near-uniform unit directions on the sphere (Fibonacci lattice).

    Parameters
    ----------
    n : int
        Number of directions.

    Returns
    -------
    (n, 3) float
        Unit vectors.
    """
    i = np.arange(n, dtype=float) + 0.5
    z = 1.0 - 2.0 * i / n
    rho = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = i * math.pi * (3.0 - math.sqrt(5.0))
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


def yaw_rotation(psi: float) -> np.ndarray:
    """(3, 3) rotation from the body frame (FRD) to NED for heading ``psi`` [rad]: a body
    vector ``b`` is ``R @ b`` in NED; NED rows ``p`` are ``p @ R`` in the body frame."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
