"""Low-level merge of velocity setpoints (paper §4 and §6.1: the behaviours send speed
setpoints to a low-level velocity controller that merges the requests of all modules).

A :class:`Setpoint` commands any subset of the four DOFs (surge u, sway v, heave w [m/s],
yaw rate r [rad/s], body FRD); a DOF left as ``NaN`` is not commanded. :func:`merge_setpoints`
takes setpoints in priority order (first = highest), lets the first module that commands a
DOF win it, sets uncommanded DOFs to zero (hover) and saturates each DOF to the vehicle limits.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..vehicle import VehicleConfig

__all__ = ["Setpoint", "merge_setpoints", "vehicle_limits"]

_NAN = float("nan")


@dataclass(frozen=True, slots=True)
class Setpoint:
    """Body-frame velocity request; ``NaN`` leaves a DOF to lower-priority modules.

    u, v, w : surge, sway, heave [m/s] (FRD: forward, starboard, down).
    r : yaw rate [rad/s], clockwise seen from above positive.
    source : name of the requesting module (for logs).
    """

    u: float = _NAN
    v: float = _NAN
    w: float = _NAN
    r: float = _NAN
    source: str = ""


def vehicle_limits(vehicle: VehicleConfig) -> tuple[float, float, float, float]:
    """Symmetric limits (u, v, w [m/s], r [rad/s]) of the vehicle."""
    return (
        vehicle.max_surge_mps,
        vehicle.max_sway_mps,
        vehicle.max_heave_mps,
        math.radians(vehicle.max_yaw_rate_degps),
    )


def merge_setpoints(
    setpoints: Sequence[Setpoint], limits: tuple[float, float, float, float]
) -> np.ndarray:
    """Merge setpoints by priority and saturate.

    Parameters
    ----------
    setpoints : highest priority first.
    limits : (4,) symmetric limits of u, v, w [m/s] and r [rad/s].

    Returns
    -------
    (4,) float: u, v, w [m/s], r [rad/s]; an uncommanded DOF is 0.
    """
    out = [0.0, 0.0, 0.0, 0.0]
    done = [False, False, False, False]
    for sp in setpoints:
        for i, val in enumerate((sp.u, sp.v, sp.w, sp.r)):
            if not done[i] and val == val:  # NaN-safe without numpy
                lim = limits[i]
                out[i] = -lim if val < -lim else lim if val > lim else val
                done[i] = True
    return np.array(out)
