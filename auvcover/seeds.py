"""Determinism: one ``numpy.random.Generator`` per simulated component (world/prior,
vehicle/current, navigation, sonar), spawned from the mission's seed with ``SeedSequence``.

Neutral: the on-line pipeline seeds the simulator with it, and mission building degrades the
prior with the same world generator, so the plan is made on the prior the run rebuilds.
"""

from __future__ import annotations

import numpy as np

__all__ = ["COMPONENTS", "component_rngs"]

#: appending keeps the earlier components' streams (SeedSequence children are indexed)
COMPONENTS = ("world", "vehicle", "navigation", "sonar", "altimeter")


def component_rngs(seed: int) -> dict[str, np.random.Generator]:
    """One generator per component, spawned from ``seed`` (order fixed by ``COMPONENTS``)."""
    children = np.random.SeedSequence(seed).spawn(len(COMPONENTS))
    return {name: np.random.default_rng(ss) for name, ss in zip(COMPONENTS, children, strict=True)}
