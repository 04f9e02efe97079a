"""Plan ↔ YAML-ready mapping (the ``plan:`` section of ``mission.yaml``).

Angles are degrees and every key carries its unit. Polylines are lists of ``[north, east]``
in local NED metres; ``origin`` and ``crs`` (at the mission's top level) place them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import MissionError
from .types import CoveragePlan, Loop, PlanParams, Transit

__all__ = ["plan_to_mapping", "plan_from_mapping"]


def _r(x: float, nd: int = 3) -> float:
    return round(float(x), nd)


def _poly(a: np.ndarray) -> list[list[float]]:
    return [[_r(v) for v in row] for row in np.asarray(a, dtype=float)]


def plan_to_mapping(plan: CoveragePlan) -> dict[str, Any]:
    """Serialise ``plan`` to plain data for YAML."""
    p = plan.params
    return {
        "params": {
            "offset_m": _r(p.offset_m),
            "aperture_deg": _r(np.degrees(p.aperture_rad)),
            "overlap": _r(p.overlap),
            "levels_m": None if p.levels_m is None else [_r(v) for v in p.levels_m],
            "top_depth_m": None if p.top_depth_m is None else _r(p.top_depth_m),
            "bottom_depth_m": None if p.bottom_depth_m is None else _r(p.bottom_depth_m),
            "launch_ne_m": None if p.launch_ne_m is None else [_r(v) for v in p.launch_ne_m],
            "order": p.order,
            "speed_mps": _r(p.speed_mps),
            "clearance_m": _r(p.clearance_m),
        },
        "delta_lambda_m": _r(plan.delta_lambda_m),
        "levels_m": [_r(v) for v in plan.levels_m],
        "total_path_m": _r(plan.total_path_m, 1),
        "estimated_duration_s": _r(plan.estimated_duration_s, 1),
        "dropped": list(plan.dropped),
        "loops": [
            {
                "level_index": loop.level_index,
                "depth_m": _r(loop.depth_m),
                "closed": bool(loop.closed),
                "length_m": _r(loop.length_m, 2),
                "start_ne_m": [_r(v) for v in loop.start],
                "start_heading_deg": _r(np.degrees(loop.start_heading_rad) % 360.0, 2),
                "path_ne_m": _poly(loop.path),
                "contour_ne_m": _poly(loop.contour),
            }
            for loop in plan.loops
        ],
        "transits": [
            {"resolution": t.resolution, "length_m": _r(t.length_m, 2), "waypoints_ned_m": _poly(t.waypoints)}
            for t in plan.transits
        ],
    }


def _arr(data: Any, where: str, cols: int) -> np.ndarray:
    try:
        a = np.asarray(data, dtype=float)
    except (TypeError, ValueError):
        raise MissionError(f"expected a list of [{cols} numbers] rows", where=where) from None
    if a.ndim != 2 or a.shape[1] != cols or len(a) < 1 or not np.all(np.isfinite(a)):
        raise MissionError(f"expected a list of [{cols} finite numbers] rows", where=where)
    return a


def _get(d: Any, key: str, where: str) -> Any:
    if not isinstance(d, dict) or key not in d:
        raise MissionError("required key is missing", where=f"{where}.{key}")
    return d[key]


def plan_from_mapping(data: Any, where: str = "plan") -> CoveragePlan:
    """Rebuild a :class:`CoveragePlan` from its mapping, with key-path errors."""
    if not isinstance(data, dict):
        raise MissionError("expected a mapping", where=where)
    pd = data.get("params") or {}
    try:
        params = PlanParams(
            offset_m=float(pd.get("offset_m", 5.0)),
            aperture_rad=float(np.radians(pd.get("aperture_deg", 60.0))),
            overlap=float(pd.get("overlap", 0.0)),
            levels_m=None if pd.get("levels_m") is None else tuple(float(v) for v in pd["levels_m"]),
            top_depth_m=pd.get("top_depth_m"),
            bottom_depth_m=pd.get("bottom_depth_m"),
            launch_ne_m=None if pd.get("launch_ne_m") is None else tuple(float(v) for v in pd["launch_ne_m"]),
            order=str(pd.get("order", "deepest-first")),
            speed_mps=float(pd.get("speed_mps", 0.3)),
            clearance_m=float(pd.get("clearance_m", 1.5)),
        )
    except (TypeError, ValueError) as exc:
        raise MissionError(f"invalid plan parameter: {exc}", where=f"{where}.params") from None
    loops = []
    for i, ld in enumerate(_get(data, "loops", where) or []):
        w = f"{where}.loops[{i}]"
        path = _arr(_get(ld, "path_ne_m", w), f"{w}.path_ne_m", 2)
        if len(path) < 2:
            raise MissionError("a path needs at least 2 points", where=f"{w}.path_ne_m")
        start = _arr([_get(ld, "start_ne_m", w)], f"{w}.start_ne_m", 2)[0]
        contour = _arr(ld.get("contour_ne_m", path.tolist()), f"{w}.contour_ne_m", 2)
        try:
            depth = float(_get(ld, "depth_m", w))
            heading = float(np.radians(float(ld.get("start_heading_deg", 0.0))))
        except (TypeError, ValueError):
            raise MissionError("expected numbers for depth_m and start_heading_deg", where=w) from None
        seg = np.linalg.norm(np.diff(path, axis=0), axis=1).sum()
        loops.append(
            Loop(
                depth_m=depth,
                closed=bool(ld.get("closed", True)),
                contour=contour,
                path=path,
                start=start,
                start_heading_rad=heading,
                length_m=float(ld.get("length_m", seg)),
                level_index=int(ld.get("level_index", 0)),
            )
        )
    transits = []
    for i, td in enumerate(data.get("transits") or []):
        w = f"{where}.transits[{i}]"
        wp = _arr(_get(td, "waypoints_ned_m", w), f"{w}.waypoints_ned_m", 3)
        transits.append(
            Transit(
                waypoints=wp,
                resolution=str(td.get("resolution", "direct")),
                length_m=float(np.linalg.norm(np.diff(wp, axis=0), axis=1).sum()),
            )
        )
    return CoveragePlan(
        params=params,
        delta_lambda_m=float(data.get("delta_lambda_m", 0.0)),
        levels_m=tuple(float(v) for v in data.get("levels_m", [lp.depth_m for lp in loops])),
        loops=tuple(loops),
        transits=tuple(transits),
        dropped=tuple(str(s) for s in data.get("dropped", [])),
        total_path_m=float(data.get("total_path_m", 0.0)),
        estimated_duration_s=float(data.get("estimated_duration_s", 0.0)),
    )
