"""The use case behind ``auvcover plan``: from a bathymetry file to the files users keep,
``mission.yaml``, ``plan.geojson``, ``plan.png``, and the machine-readable summary (issue 2 §4;
paper §5.1).

:func:`plan_file` checks every output path, loads the prior, plans (``planning/``), builds
the mission (``mission/build.py``), writes the outputs atomically, and returns what the CLI
displays. It sits above ``planning/``, ``mission/`` and ``report/`` so that none of them has
to import another upwards.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from .fileio import atomic_path, atomic_write_text, check_output_path
from .mission.build import build_mission, mission_text, planning_prior, relative_source
from .mission.schema import Mission, apply_overrides, check_sonar_range
from .planning.core import cone_bias_warnings, plan
from .planning.geojson import plan_to_geojson
from .planning.types import CoveragePlan, PlanParams

__all__ = ["PlanResult", "plan_file", "plan_summary"]


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What ``plan_file`` produced: the plan, the mission and the written paths."""

    plan: CoveragePlan
    mission: Mission
    mission_path: Path
    plot_path: Path | None
    geojson_path: Path | None


def plan_summary(cplan: CoveragePlan, mission_path: str | None = None) -> dict[str, Any]:
    """The ``--json`` document: spacing, levels, loops, dropped items, transits, estimates."""
    return {
        "delta_lambda_m": round(cplan.delta_lambda_m, 4),
        "levels_m": [round(d, 4) for d in cplan.levels_m],
        "loops": [
            {
                "index": i + 1,
                "level_index": lp.level_index,
                "depth_m": round(lp.depth_m, 4),
                "closed": bool(lp.closed),
                "contour_closed": bool(lp.contour_closed),
                "n_edges": int(lp.n_edges),
                "length_m": round(lp.length_m, 3),
                "start_ne_m": [round(float(v), 3) for v in lp.start],
                "start_n_m": round(float(lp.start[0]), 3),
                "start_e_m": round(float(lp.start[1]), 3),
                "start_heading_deg": round(float(np.degrees(lp.start_heading_rad)) % 360.0, 2),
            }
            for i, lp in enumerate(cplan.loops)
        ],
        "edges_per_level": [
            {"depth_m": round(d, 4), "closed": c, "open": o}
            for d, (c, o) in zip(cplan.levels_m, cplan.edge_counts, strict=False)
        ],
        "dropped": list(cplan.dropped),
        "warnings": list(cplan.warnings),
        "transits": [
            {"to_loop": i + 1, "resolution": t.resolution, "length_m": round(t.length_m, 3)}
            for i, t in enumerate(cplan.transits)
        ],
        "total_path_m": round(cplan.total_path_m, 3),
        "estimated_duration_s": round(cplan.estimated_duration_s, 1),
        "mission": mission_path,
    }


def plan_file(
    source: str,
    params: PlanParams,
    output: str | os.PathLike[str],
    *,
    name: str | None = None,
    z_is_depth: bool = False,
    file_frame: str = "enu",
    plot: str | os.PathLike[str] | None = None,
    geojson: str | os.PathLike[str] | None = None,
    sonar_max_range_m: float | None = None,
    overrides: Sequence[str] = (),
) -> PlanResult:
    """Plan ``source`` (a bathymetry file or ``builtin:NAME``) and write the outputs.

    Every output path is checked before any work, so a missing folder fails at once and
    nothing is written. Outputs are written atomically. ``overrides`` are ``KEY=VALUE``
    mission values (``--set``, see :func:`~auvcover.mission.schema.apply_overrides`),
    validated before the bathymetry is read. The duration estimate uses the mission's speeds
    (``control.horizontal.sway_speed_mps``, ``vehicle.transit_speed_mps``, after
    ``overrides``): they replace ``params``' own.
    """
    from .bathymetry import load

    mission_path = check_output_path(output, "--output")
    plot_path = check_output_path(plot, "--plot") if plot else None
    geojson_path = check_output_path(geojson, "--geojson") if geojson else None
    base = Mission()
    if overrides:  # fail on a bad --set before the (possibly long) planning
        base = apply_overrides(Mission(), overrides, check_range=False)[0]
    params = replace(
        params,
        speed_mps=base.control.horizontal.sway_speed_mps,
        transit_speed_mps=base.vehicle.transit_speed_mps,
    )
    bathy = planning_prior(load(source, z_is_depth=z_is_depth, file_frame=file_frame), base)
    cplan = plan(bathy, params)
    stem = Path(source).stem if not source.startswith("builtin:") else source.split(":", 1)[1]
    mission = build_mission(
        bathy,
        cplan,
        source=relative_source(source, mission_path),
        name=name or stem,
        z_is_depth=z_is_depth,
        file_frame=file_frame,
        sonar_max_range_m=sonar_max_range_m,
    )
    check_sonar_range(mission, "--sonar-max-range-m")
    mission, comments = apply_overrides(mission, overrides)
    # the sonar's cone on gentle flanks: known only with the mission's sonar (after --set)
    extra = cone_bias_warnings(
        bathy,
        cplan,
        mission.sonar.beam_width_deg,
        mission.control.horizontal.distance_tolerance_m,
    )
    if extra:
        cplan = replace(cplan, warnings=(*cplan.warnings, *extra))
        mission = replace(mission, plan=cplan)
    text = mission_text(mission, comments)
    if geojson_path is not None:
        doc = plan_to_geojson(cplan, bathy.origin, bathy.crs)
        atomic_write_text(geojson_path, json.dumps(doc), "--geojson")
    if plot_path is not None:
        from .report.plan_plot import plot_plan

        with atomic_path(plot_path, "--plot") as tmp:
            plot_plan(
                bathy,
                cplan,
                tmp,
                fmt=plot_path.suffix.lstrip(".") or "png",
                title=f"{mission.name}: Ω = {params.offset_m:g} m, "
                f"Δλ = {cplan.delta_lambda_m:.2f} m",
            )
    atomic_write_text(mission_path, text, "--output")
    return PlanResult(cplan, mission, mission_path, plot_path, geojson_path)
