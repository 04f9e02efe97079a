"""GIRONA 500-like hovering vehicle, 4 DOF (paper §6): surge, sway, heave, yaw.

The low-level velocity controller and thrusters are lumped into a first-order response per
degree of freedom, the model COLA2's velocity controller makes the real vehicle look like::

    nu_c   = clip(nu_ref, ±max speed)                     (speed limits)
    nu'    = nu_c + (nu - nu_c) · exp(-dt / tau)           (first order, exact over dt)
    nu+    = nu + clip(nu' - nu, ±max accel · dt)          (acceleration limits)

with the time constants, speed and acceleration limits of :class:`VehicleConfig` (one place).
Roll and pitch are passively stable and held at 0. The body velocity ``nu`` is relative to
the water; the water current (constant plus a slowly varying seeded part) is added to the
NED motion, so the ground velocity is ``R(psi) · (u, v) + current``. Depth cannot go above
the surface (d >= 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..angles import wrap_angle
from ..environment import CurrentConfig
from ..vehicle import VehicleConfig, velocity_response

__all__ = ["VehicleState", "Vehicle", "Current", "wrap_angle"]


@dataclass
class VehicleState:
    """Pose and body velocity.

    Attributes
    ----------
    eta : (4,) float
        n, e, d [m] (NED), psi [rad] (0 = north, clockwise positive).
    nu : (4,) float
        u, v, w [m/s] (body FRD, relative to the water), r [rad/s].
    """

    eta: np.ndarray
    nu: np.ndarray

    def copy(self) -> VehicleState:
        return VehicleState(self.eta.copy(), self.nu.copy())


class Current:
    """Water current in NED [m/s]: constant plus a slowly varying, seeded part.

    The varying part of each horizontal component is ``gust · sin(2π t / (T·f) + φ)`` with
    the period factor ``f`` in [0.7, 1.3] and the phase ``φ`` drawn once from ``rng``
    (T = ``gust_period_s``), so it is smooth, bounded by ``gust_mps`` and reproducible.
    """

    def __init__(self, cfg: CurrentConfig, rng: np.random.Generator) -> None:
        self.cfg = cfg
        f = rng.uniform(0.7, 1.3, size=2)
        self._w = 2.0 * math.pi / (cfg.gust_period_s * f)
        self._phi = rng.uniform(0.0, 2.0 * math.pi, size=2)
        # the same numbers as plain floats (the step loop is scalar)
        self._wf = tuple(self._w.tolist())
        self._phif = tuple(self._phi.tolist())
        self._base = (cfg.north_mps, cfg.east_mps, cfg.gust_mps)

    def at(self, t: float) -> tuple[float, float, float]:
        """Current (north, east, down) [m/s] at time ``t`` [s]."""
        cn, ce, g = self._base
        w0, w1 = self._wf
        p0, p1 = self._phif
        return (cn + g * math.sin(w0 * t + p0), ce + g * math.sin(w1 * t + p1), 0.0)


class Vehicle:
    """The simulated vehicle (truth).

    Parameters
    ----------
    cfg : VehicleConfig
        Limits and time constants.
    current : CurrentConfig
        Water current.
    rng : numpy.random.Generator
        The vehicle component's generator (current's varying part).
    initial : VehicleState
        Initial state.

    Attributes
    ----------
    state : VehicleState
        Current true state.
    ground_velocity : (3,) float
        NED velocity over ground of the last step [m/s] (what a DVL measures).
    ground_velocity_f : tuple of 3 float
        The same, as plain floats.
    """

    def __init__(
        self,
        cfg: VehicleConfig,
        current: CurrentConfig,
        rng: np.random.Generator,
        initial: VehicleState,
    ) -> None:
        self.cfg = cfg
        self.current = Current(current, rng)
        self.state = VehicleState(
            np.asarray(initial.eta, dtype=float).copy(), np.asarray(initial.nu, dtype=float).copy()
        )
        self.ground_velocity = np.zeros(3)
        self.ground_velocity_f = (0.0, 0.0, 0.0)
        self._decay: dict[float, tuple[float, ...]] = {}
        self._vmax = (
            cfg.max_surge_mps,
            cfg.max_sway_mps,
            cfg.max_heave_mps,
            math.radians(cfg.max_yaw_rate_degps),
        )
        self._amax = (cfg.max_accel_mps2,) * 3 + (math.radians(cfg.max_yaw_accel_degps2),)
        self._tau = (cfg.surge_tau_s, cfg.sway_tau_s, cfg.heave_tau_s, cfg.yaw_tau_s)

    def step(self, nu_ref: np.ndarray, dt: float, t: float) -> VehicleState:
        """Advance the vehicle by ``dt``.

        Parameters
        ----------
        nu_ref : (4,) float
            Velocity setpoint u, v, w [m/s], r [rad/s] for the low-level controller.
        dt : float
            Step [s].
        t : float
            Time at the start of the step [s] (for the current).

        Returns
        -------
        VehicleState
            The new state (fresh arrays; the previous state object is left untouched).
        """
        nu = self.state.nu.tolist()
        ref = nu_ref.tolist() if isinstance(nu_ref, np.ndarray) else [float(x) for x in nu_ref]
        decay = self._decay.get(dt)
        if decay is None:
            decay = self._decay[dt] = tuple(math.exp(-dt / tau) for tau in self._tau)
        new = [0.0, 0.0, 0.0, 0.0]
        for i in range(4):
            new[i] = velocity_response(nu[i], ref[i], self._vmax[i], decay[i], self._amax[i] * dt)
        n, e, d, psi = self.state.eta.tolist()
        psi_mid = psi + 0.5 * new[3] * dt
        c, s = math.cos(psi_mid), math.sin(psi_mid)
        cn, ce, cd = self.current.at(t)
        vn = c * new[0] - s * new[1] + cn
        ve = s * new[0] + c * new[1] + ce
        vd = new[2] + cd
        d_new = d + vd * dt
        if d_new < 0.0:
            d_new = 0.0
            vd = -d / dt
        eta = np.array([n + vn * dt, e + ve * dt, d_new, wrap_angle(psi + new[3] * dt)])
        #: the same as plain floats, for scalar consumers (navigation, the runner)
        self.ground_velocity_f = (vn, ve, vd)
        self.ground_velocity = np.array(self.ground_velocity_f)
        self.state = VehicleState(eta, np.array(new))
        return self.state
