"""Plan ↔ YAML-ready mapping (the ``plan:`` section of ``mission.yaml``).

Angles are degrees and every key carries its unit. Polylines are lists of ``[north, east]``
in local NED metres; ``origin`` and ``crs`` (at the mission's top level) place them.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from ..errors import MissionError
from .types import CoveragePlan, Loop, PlanParams, Transit

__all__ = ["plan_to_mapping", "plan_from_mapping", "plan_yaml_text"]


def _r(x: float, nd: int = 3) -> float:
    return round(float(x), nd)


def _poly(a: np.ndarray) -> list[list[float]]:
    return np.round(np.asarray(a, dtype=float), 3).tolist()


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
            "transit_speed_mps": _r(p.transit_speed_mps),
            "edge_order": p.edge_order,
            "min_level_depth_m": _r(p.min_level_depth_m),
            "min_path_length_m": _r(p.min_path_length_m),
            "reach_factor": _r(p.reach_factor),
            "arc_segments": int(p.arc_segments),
            "transit_step_m": _r(p.transit_step_m),
            "two_opt_max_loops": int(p.two_opt_max_loops),
            "simplify_fraction": _r(p.simplify_fraction, 4),
            "side_probe_m": _r(p.side_probe_m),
            "report_uncovered_fraction": _r(p.report_uncovered_fraction),
            "seabed_clearance_m": _r(p.seabed_clearance_m),
            "max_seabed_fraction": _r(p.max_seabed_fraction),
        },
        "delta_lambda_m": _r(plan.delta_lambda_m),
        "levels_m": [_r(v) for v in plan.levels_m],
        "total_path_m": _r(plan.total_path_m, 1),
        "estimated_duration_s": _r(plan.estimated_duration_s, 1),
        "dropped": list(plan.dropped),
        "warnings": list(plan.warnings),
        "edges_per_level": [
            {"depth_m": _r(d), "closed": int(c), "open": int(o)}
            for d, (c, o) in zip(plan.levels_m, plan.edge_counts, strict=False)
        ],
        "loops": [
            {
                "level_index": loop.level_index,
                "depth_m": _r(loop.depth_m),
                "closed": bool(loop.closed),
                "contour_closed": bool(loop.contour_closed),
                "n_edges": int(loop.n_edges),
                "length_m": _r(loop.length_m, 2),
                "start_ne_m": [_r(v) for v in loop.start],
                "start_heading_deg": _r(np.degrees(loop.start_heading_rad) % 360.0, 2),
                "path_ne_m": _poly(loop.path),
                "contour_ne_m": _poly(loop.contour),
            }
            for loop in plan.loops
        ],
        "transits": [
            {
                "resolution": t.resolution,
                "length_m": _r(t.length_m, 2),
                "waypoints_ned_m": _poly(t.waypoints),
            }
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


_OPTIONAL_PARAMS = {
    "clearance_m": float,
    "transit_speed_mps": float,
    "edge_order": str,
    "min_level_depth_m": float,
    "min_path_length_m": float,
    "reach_factor": float,
    "arc_segments": int,
    "transit_step_m": float,
    "two_opt_max_loops": int,
    "simplify_fraction": float,
    "side_probe_m": float,
    "report_uncovered_fraction": float,
    "seabed_clearance_m": float,
    "max_seabed_fraction": float,
}


def plan_from_mapping(data: Any, where: str = "plan") -> CoveragePlan:
    """Rebuild a :class:`CoveragePlan` from its mapping, with key-path errors."""
    if not isinstance(data, dict):
        raise MissionError("expected a mapping", where=where)
    pd = data.get("params") or {}
    d = PlanParams()

    def opt(k: str) -> float | None:
        return None if pd.get(k) is None else float(pd[k])

    try:
        params = PlanParams(
            offset_m=float(pd.get("offset_m", d.offset_m)),
            aperture_rad=float(np.radians(pd.get("aperture_deg", np.degrees(d.aperture_rad)))),
            overlap=float(pd.get("overlap", d.overlap)),
            levels_m=None
            if pd.get("levels_m") is None
            else tuple(float(v) for v in pd["levels_m"]),
            top_depth_m=opt("top_depth_m"),
            bottom_depth_m=opt("bottom_depth_m"),
            launch_ne_m=None
            if pd.get("launch_ne_m") is None
            else tuple(float(v) for v in pd["launch_ne_m"]),
            order=str(pd.get("order", d.order)),
            speed_mps=float(pd.get("speed_mps", d.speed_mps)),
            **{
                k: cast(pd[k])
                for k, cast in _OPTIONAL_PARAMS.items()
                if k in pd and pd[k] is not None
            },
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
            raise MissionError(
                "expected numbers for depth_m and start_heading_deg", where=w
            ) from None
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
                n_edges=int(ld.get("n_edges", 1)),
                contour_closed=bool(ld.get("contour_closed", ld.get("closed", True))),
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
        warnings=tuple(str(s) for s in data.get("warnings", [])),
        edge_counts=tuple(
            (int(c.get("closed", 0)), int(c.get("open", 0)))
            for c in data.get("edges_per_level", [])
            if isinstance(c, dict)
        ),
    )


def _emit(key: str, value: Any, indent: int, out: list[str]) -> None:
    pad = " " * indent
    if isinstance(value, dict) and value:
        out.append(f"{pad}{key}:")
        for k, v in value.items():
            _emit(k, v, indent + 2, out)
    elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        out.append(f"{pad}{key}:")
        for item in value:
            sub: list[str] = []
            for k, v in item.items():
                _emit(k, v, indent + 4, sub)
            # the first key goes on the dash line
            sub[0] = f"{pad}  - {sub[0][indent + 4 :]}"
            out.extend(sub)
    else:
        # JSON scalars and flow sequences are valid YAML; json's C encoder keeps long
        # polylines fast to write
        out.append(f"{pad}{key}: {json.dumps(value, ensure_ascii=False)}")


def plan_yaml_text(plan: CoveragePlan) -> str:
    """The ``plan:`` section of ``mission.yaml`` as YAML text, polylines in flow style.

    Same content as :func:`plan_to_mapping`, written without PyYAML's emitter, which takes
    seconds on plans of tens of thousands of points. ``yaml.safe_load`` reads it back.
    """
    out: list[str] = []
    _emit("plan", plan_to_mapping(plan), 0, out)
    return "\n".join(out) + "\n"
