"""Mission section ``estimation``: regions of interest and the line fit (METHOD.md §3.2)."""

from __future__ import annotations

from dataclasses import dataclass

from ..config import field

__all__ = ["EstimationConfig"]


@dataclass(frozen=True)
class EstimationConfig:
    min_points: int = field(6, doc="occupied cells a region needs to detect a profile", ge=2)
    update_period_s: float = field(0.3, doc="time between profile estimates", gt=0.0)
    reach_factor: float = field(2.0, doc="regions extend this many offsets δ from the hull", gt=0.0)
    lateral_margin_m: float = field(
        1.0, doc="regions extend this far beyond the hull sideways", ge=0.0
    )
    out_of_plane_margin_m: float = field(
        0.5,
        doc="regions extend this far beyond the hull across the scanned plane (up/down in horizontal mode, port/starboard in vertical mode)",
        ge=0.0,
    )
