"""Mission section ``mapping``: the OctoMap local map."""

from __future__ import annotations

from dataclasses import dataclass

from ..config import field

__all__ = ["MappingConfig"]


@dataclass(frozen=True)
class MappingConfig:
    resolution_m: float = field(0.2, doc="OctoMap leaf size", gt=0.0)
    prob_hit: float = field(0.7, doc="occupancy probability of a return", gt=0.5, lt=1.0)
    prob_miss: float = field(0.4, doc="occupancy probability of a traversed cell", gt=0.0, lt=0.5)
    clamp_min: float = field(0.12, doc="lower clamping threshold", gt=0.0, lt=0.5)
    clamp_max: float = field(0.97, doc="upper clamping threshold", gt=0.5, lt=1.0)
    subsector_deg: float = field(
        10.0, doc="beams are inserted in sub-sectors of this angle", gt=0.0
    )
    local_radius_m: float = field(
        30.0, doc="cells farther than this from the vehicle are dropped", gt=0.0
    )
    prune_distance_m: float = field(
        5.0,
        doc="far index entries are dropped each time the vehicle has moved this far",
        gt=0.0,
    )
    free_margin_m: float = field(
        0.4,
        doc="a return clears free space only up to this much short of it, so beams grazing an oblique surface do not erase it; 0 clears up to the return cell",
        ge=0.0,
    )
    window_s: float = field(
        60.0,
        doc="the map tree is replaced by a fresh one every two windows (memory stays flat); the fresh tree starts receiving the beams `overlap_s` before it takes over",
        gt=0.0,
    )
    overlap_s: float = field(
        45.0,
        doc="how long a fresh tree receives the beams alongside the map tree before replacing it (capped at window_s): right after a replacement the map holds only this much of the past; longer overlaps insert every beam into two trees for longer, the costliest part of mapping (seamount, 5 seeds: max distance error 1.11-1.17 m with 60 s, 1.13-1.22 m with 45 s, 1.13-1.45 m with 30 s, 1.21-1.36 m with 20 s)",
        gt=0.0,
    )
    misses_to_reach: bool = field(
        False,
        doc="a beam without return clears free space only out to the farthest corner of the boxes the map is read in (estimation regions, safety lookahead) instead of the sonar's full range: about 4 % less CPU on the seamount, but cells left uncleared beyond that come into reach as the vehicle moves (seamount seed 0: max distance error 1.28 -> 1.81 m); false clears up to sonar.max_range_m",
    )
    roll_in_loops: bool = field(
        False,
        doc="coverage missions reset the map at each loop and approach, which bounds it (a loop revisits its own band), so its tree is not replaced within a loop (no second tree fed alongside: ~1 % less CPU, 10 MB less memory on the seamount, the same figures); true replaces it every two windows there too, as a transect always does (window_s, overlap_s)",
    )
    per_beam_pose: bool = field(
        True,
        doc="place each beam with the navigation pose at its own time (motion correction); false uses the pose of the sub-sector's last beam",
    )
