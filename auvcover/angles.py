"""Angle helpers shared by the simulator and the controllers (SI: radians)."""

from __future__ import annotations

import math

__all__ = ["wrap_angle"]


def wrap_angle(a: float) -> float:
    """Angle [rad] wrapped to ``[-π, π)``."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi
