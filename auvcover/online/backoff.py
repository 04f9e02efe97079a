"""Legacy true-clearance back-off, to be replaced by the sensor-based safety filter (issue 13).

When the scoring monitor (:class:`~auvcover.sim.scoring.ClearanceMonitor`) reports that a
contact episode began, the vehicle backs off for ``executor.back_off_s`` at transit speed
along the gradient of the true clearance (finite differences of the true world), which
overrides the executor's setpoint. Still touching the world after backing off, it backs off
again, or the follower would drive on into the structure and the hull pass through it
(inside the margin but clear, the follower takes over as before).

This is an oracle (it reads the true world): it is kept, isolated here and unchanged in
behaviour, only until the sensor-based filter takes its place in the loop's safety-filter
stage.
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.scoring import CONTACT, TOUCHING
from ..sim.world import World

__all__ = ["LegacyBackoff"]


class LegacyBackoff:
    """The back-off manoeuvre along the true clearance gradient.

    Parameters
    ----------
    world : the true world (``clearance(eta, size)`` [m]).
    size : hull length, width, height [m].
    speed_mps : back-off speed (the vehicle's transit speed) [m/s].
    back_off_s : how long one back-off lasts [s].
    """

    def __init__(
        self, world: World, size: tuple[float, float, float], speed_mps: float, back_off_s: float
    ):
        self.world = world
        self.size = size
        self.speed = speed_mps
        self.back_off_s = back_off_s
        self.back_until = -math.inf
        self.back_dir = np.zeros(3)

    def active(self, t: float) -> bool:
        """Backing off at ``t``."""
        return t < self.back_until

    def react(self, t: float, eta: np.ndarray, outcome: str | None) -> None:
        """Start (or renew) a back-off after a clearance check's ``outcome``."""
        if outcome == CONTACT or (outcome == TOUCHING and t >= self.back_until):
            self.back_dir = self._gradient(eta)
            self.back_until = t + self.back_off_s

    def __call__(self, t: float, nu_ref: np.ndarray, eta: np.ndarray) -> np.ndarray:
        """The safety filter: ``nu_ref`` (4,) body velocity setpoint, or the back-off's while
        backing off (rotated into the body frame with the true heading of ``eta``)."""
        if t >= self.back_until:
            return nu_ref
        vn, ve, vd = self.speed * self.back_dir
        c, s = math.cos(eta[3]), math.sin(eta[3])
        return np.array([c * vn + s * ve, -s * vn + c * ve, vd, 0.0])

    def _gradient(self, eta: np.ndarray) -> np.ndarray:
        h = 0.25
        g = np.zeros(3)
        for i in range(3):
            ep, em = eta.copy(), eta.copy()
            ep[i] += h
            em[i] -= h
            g[i] = self.world.clearance(ep, self.size) - self.world.clearance(em, self.size)
        n = float(np.linalg.norm(g))
        if n < 1e-9:
            return np.array([-math.cos(eta[3]), -math.sin(eta[3]), 0.0])  # straight back
        return g / n
