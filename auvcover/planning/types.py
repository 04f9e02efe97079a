"""Data that flows out of planning: :class:`PlanParams`, :class:`Loop`, :class:`Transit`,
:class:`CoveragePlan` (METHOD.md §5, paper §5.1)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["PlanParams", "Loop", "Transit", "CoveragePlan"]


@dataclass(frozen=True)
class PlanParams:
    """Planning parameters (SI inside; the CLI and YAML use degrees).

    offset_m : Ω, the distance kept from the structure [m].
    aperture_rad : α, the imaging sensor's vertical aperture [rad].
    overlap : fraction of footprint overlap between levels, in [0, 1).
    levels_m : explicit level depths [m]; overrides the Δλ spacing when given.
    top_depth_m, bottom_depth_m : depth band for automatic levels [m].
    launch_ne_m : (north, east) of the launch point, local [m].
    order : ``"deepest-first"`` or ``"shallowest-first"``.
    speed_mps : along-track speed used for duration estimates [m/s].
    clearance_m : transit clearance from the prior (vehicle half-size plus margin) [m].
    """

    offset_m: float = 5.0
    aperture_rad: float = float(np.radians(60.0))
    overlap: float = 0.0
    levels_m: tuple[float, ...] | None = None
    top_depth_m: float | None = None
    bottom_depth_m: float | None = None
    launch_ne_m: tuple[float, float] | None = None
    order: str = "deepest-first"
    speed_mps: float = 0.3
    clearance_m: float = 1.5


@dataclass(frozen=True, eq=False)
class Loop:
    """One intersection edge of the prior with a horizontal plane, and its followed path.

    depth_m : level depth λ [m].
    closed : True for a closed loop, False for an open profile (runs into the grid
        boundary or a no-data hole).
    contour : (n, 2) float, [m] north, east; the edge itself. Closed loops repeat the
        first point at the end.
    path : (m, 2) float, [m] north, east; the edge offset by Ω into the water, oriented so the
        vehicle faces the structure and advances to starboard (structure on the left of the
        track). Closed paths repeat the first point at the end.
    start : (2,) float, start point on ``path`` [m] north, east.
    start_heading_rad : heading at the start, facing the structure [rad].
    length_m : path length [m].
    level_index : index of the level in the plan's level list.
    """

    depth_m: float
    closed: bool
    contour: np.ndarray
    path: np.ndarray
    start: np.ndarray
    start_heading_rad: float
    length_m: float
    level_index: int = 0


@dataclass(frozen=True, eq=False)
class Transit:
    """A move between consecutive start points.

    waypoints : (k, 3) float, [m] north, east, depth, from the previous start (or launch) to
        the next start point, including both ends.
    resolution : ``"direct"``, ``"over"`` (ascend, move, descend) or ``"around"``.
    length_m : 3D length [m].
    """

    waypoints: np.ndarray
    resolution: str
    length_m: float


@dataclass(frozen=True, eq=False)
class CoveragePlan:
    """The ordered plan: loops[i] is reached by transits[i] (transits[0] starts at launch)."""

    params: PlanParams
    delta_lambda_m: float
    levels_m: tuple[float, ...]
    loops: tuple[Loop, ...]
    transits: tuple[Transit, ...]
    dropped: tuple[str, ...] = field(default_factory=tuple)
    total_path_m: float = 0.0
    estimated_duration_s: float = 0.0
