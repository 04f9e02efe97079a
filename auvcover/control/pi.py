"""PI controller with anti-windup and output saturation (paper §4: "the behaviours use
proportional-integral (PI) controllers to generate speed commands").

Anti-windup is by clamping (conditional integration): the integral stops growing while the
output is saturated and the error would push it further into saturation, and the integral
term alone is bounded by the output limit. Plain floats, no numpy: this runs every step.
"""

from __future__ import annotations

from ..angles import wrap_angle

__all__ = ["PI", "clamp", "wrap_angle"]


def clamp(x: float, lo: float, hi: float) -> float:
    """``x`` limited to ``[lo, hi]``."""
    return lo if x < lo else hi if x > hi else x


class PI:
    """``out = kp·e + ki·∫e dt``, saturated to ``±limit``, with clamping anti-windup.

    Parameters
    ----------
    kp : proportional gain [out / error].
    ki : integral gain [out / (error·s)].
    limit : output saturation, symmetric [out units]; must be > 0.
    """

    __slots__ = ("kp", "ki", "limit", "integral", "last_output")

    def __init__(self, kp: float, ki: float, limit: float):
        if limit <= 0.0:
            raise ValueError("PI limit must be positive")
        self.kp = float(kp)
        self.ki = float(ki)
        self.limit = float(limit)
        #: the integral term ki·∫e dt [out units], kept within ±limit
        self.integral = 0.0
        self.last_output = 0.0

    def reset(self) -> None:
        """Forget the integral (used when a behaviour is (re)engaged)."""
        self.integral = 0.0
        self.last_output = 0.0

    def update(self, error: float, dt: float) -> float:
        """One step: returns the saturated output for ``error`` over a step of ``dt`` [s]."""
        p = self.kp * error
        candidate = self.integral + self.ki * error * dt
        unsat = p + candidate
        lim = self.limit
        # conditional integration: integrate unless it deepens a saturation
        if not ((unsat > lim and error > 0.0) or (unsat < -lim and error < 0.0)):
            self.integral = clamp(candidate, -lim, lim)
        out = clamp(p + self.integral, -lim, lim)
        self.last_output = out
        return out
