"""Helpers for tests of code that consumes auvcover's data types (as ``shapely.testing``).

:func:`estimate` builds a real :class:`~auvcover.estimation.ProfileEstimate` with defaults,
so follower and executor tests feed exactly the type the runner feeds them.
"""

from __future__ import annotations

import math

from .estimation.profile import ProfileEstimate

__all__ = ["estimate"]


def estimate(
    *,
    region: str = "front",
    a: float = 0.0,
    b: float = math.nan,
    d: float = 5.0,
    n: int = 20,
    t: float = 0.0,
    t_newest: float = 0.0,
    detected: bool = True,
) -> ProfileEstimate:
    """A profile estimate: slope ``a``, intercept ``b`` [m], d̂ ``d`` [m], ``n`` cells."""
    return ProfileEstimate(
        region=region, t=t, a=a, b=b, d=d, n=n, t_newest=t_newest, detected=detected
    )
