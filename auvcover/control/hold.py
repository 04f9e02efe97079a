"""Depth hold, heading hold and waypoint guidance: the "external modules" the paper's
followers rely on (§4.1: depth held by a separate controller; §4.2: heading held) and the
motions of the task executor between loops (§5.2: dive, transit, surface).
"""

from __future__ import annotations

import math

from .config import DepthConfig
from .pi import PI, clamp, wrap_angle
from .setpoint import Setpoint

__all__ = ["DepthHold", "CrossTrackHold", "heading_rate", "goto_setpoint"]


class DepthHold:
    """PI on the depth error → heave speed w [m/s] (positive down).

    Parameters
    ----------
    cfg : gains.
    max_heave_mps : output saturation [m/s].
    """

    def __init__(self, cfg: DepthConfig, max_heave_mps: float):
        self.pi = PI(cfg.kp, cfg.ki, max_heave_mps)

    def reset(self) -> None:
        self.pi.reset()

    def step(self, depth_ref_m: float, depth_m: float, dt: float) -> float:
        """Heave speed [m/s] driving ``depth_m`` to ``depth_ref_m``."""
        return self.pi.update(depth_ref_m - depth_m, dt)


class CrossTrackHold:
    """PI on the cross-track error of a straight line → body sway v [m/s].

    Keeps a transect on its line while the vertical follower (surge, heave, yaw only)
    works: without it the current and the heading bias push the vehicle sideways (0.03 m/s
    of current is 6 m over the C object's transect). The correction is commanded along the
    line's normal and projected on the body's sway axis, so it also holds with the heading
    turned 180° under a ceiling.

    Parameters
    ----------
    kp, ki : gains [1/s], [1/s²]; max_sway_mps : output saturation [m/s].
    origin_ne : a point of the line (north, east) [m]; heading_rad : its direction.
    """

    def __init__(
        self,
        kp: float,
        ki: float,
        max_sway_mps: float,
        origin_ne: tuple[float, float],
        heading_rad: float,
    ):
        self.pi = PI(kp, ki, max_sway_mps)
        self.origin = (float(origin_ne[0]), float(origin_ne[1]))
        self.heading = float(heading_rad)
        self._c, self._s = math.cos(self.heading), math.sin(self.heading)

    def along(self, north_m: float, east_m: float) -> float:
        """Distance along the line from its origin [m], positive in its direction."""
        return (north_m - self.origin[0]) * self._c + (east_m - self.origin[1]) * self._s

    def error(self, north_m: float, east_m: float) -> float:
        """Signed distance to the line [m], positive to starboard of its direction."""
        return -(north_m - self.origin[0]) * self._s + (east_m - self.origin[1]) * self._c

    def step(self, north_m: float, east_m: float, psi: float, dt: float) -> float:
        """Body sway [m/s] back towards the line, at heading ``psi`` [rad]."""
        v_normal = self.pi.update(-self.error(north_m, east_m), dt)
        return v_normal * math.cos(psi - self.heading)


def heading_rate(psi_ref: float, psi: float, kp: float, r_max: float) -> float:
    """Proportional heading hold: yaw rate [rad/s] = kp·wrap(ψref − ψ), saturated to ±r_max."""
    return clamp(kp * wrap_angle(psi_ref - psi), -r_max, r_max)


def goto_setpoint(
    eta: tuple[float, float, float, float],
    target_ned: tuple[float, float, float],
    speed_mps: float,
    psi_ref: float,
    heading_kp: float,
    r_max: float,
    slow_radius_m: float,
) -> Setpoint:
    """Straight-line 3D move towards ``target_ned`` at ``speed_mps`` while holding ``psi_ref``.

    The velocity is commanded in NED along the straight segment to the target (the transit
    segments were checked against the prior as straight lines), and rotated into the body
    frame, so the vehicle can move in any direction while it faces ``psi_ref`` (hovering AUV).
    Within ``slow_radius_m`` the speed ramps down linearly to avoid overshoot.

    Parameters
    ----------
    eta : (4,) estimated north, east, depth [m], heading [rad].
    target_ned : (3,) [m].
    """
    dn = target_ned[0] - eta[0]
    de = target_ned[1] - eta[1]
    dd = target_ned[2] - eta[2]
    dist = math.sqrt(dn * dn + de * de + dd * dd)
    if dist < 1e-9:
        vn = ve = vd = 0.0
    else:
        s = speed_mps * min(1.0, dist / slow_radius_m) / dist
        vn, ve, vd = dn * s, de * s, dd * s
    c, sn = math.cos(eta[3]), math.sin(eta[3])
    u = c * vn + sn * ve
    v = -sn * vn + c * ve
    return Setpoint(u, v, vd, heading_rate(psi_ref, eta[3], heading_kp, r_max), "goto")
