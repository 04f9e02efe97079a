"""From a plan to the files users keep: ``mission.yaml``, ``plan.geojson``, ``plan.png``, and
the machine-readable summary (issue 2 §4; paper §5.1).

:func:`plan_file` is the use case behind ``auvcover plan``: check every output path, load
the prior, plan, write the outputs atomically, and return what the CLI displays.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..bathymetry.core import Bathymetry
from ..control.config import ControlConfig
from ..fileio import atomic_path, atomic_write_text, check_distinct_outputs, check_output_path
from ..mapping.config import MappingConfig
from ..mission.schema import (
    Mission,
    apply_overrides,
    check_sonar_range,
    check_world_source,
    dump_mission,
    sonar_range_needed,
)
from ..sim.config import SonarConfig, VehicleConfig, WorldConfig
from .core import cone_bias_warnings, plan
from .geojson import plan_to_geojson
from .io import plan_yaml_text
from .types import CoveragePlan, PlanParams

__all__ = [
    "PlanResult",
    "plan_file",
    "build_mission",
    "mission_text",
    "plan_summary",
    "planning_prior",
    "relative_source",
]


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What ``plan_file`` produced: the plan, the mission and the written paths."""

    plan: CoveragePlan
    mission: Mission
    mission_path: Path
    plot_path: Path | None
    geojson_path: Path | None


def relative_source(source: str, mission_path: str | os.PathLike[str]) -> str:
    """``source`` relative to the mission file's folder (``builtin:`` names kept)."""
    if source.startswith("builtin:"):
        return source
    folder = Path(mission_path).resolve().parent
    return Path(os.path.relpath(Path(source).resolve(), folder)).as_posix()


def build_mission(
    bathy: Any,
    cplan: CoveragePlan,
    *,
    source: str,
    name: str,
    z_is_depth: bool = False,
    file_frame: str = "enu",
    sonar_max_range_m: float | None = None,
) -> Mission:
    """A coverage mission embedding ``cplan`` with every other section at its default.

    ``source`` is written as given (make it relative to the mission file first);
    ``control.horizontal.offset_m`` is set to Ω.
    """
    control = ControlConfig()
    control = replace(
        control, horizontal=replace(control.horizontal, offset_m=cplan.params.offset_m)
    )
    sonar = SonarConfig()
    mapping = MappingConfig()
    if sonar_max_range_m is not None:
        sonar = replace(sonar, max_range_m=float(sonar_max_range_m))
        sonar.validate("sonar")
    else:
        # a large Ω needs a longer range than the default (the SeaKing reaches 100 m)
        need = float(np.ceil(sonar_range_needed(cplan.params.offset_m, VehicleConfig())))
        if sonar.max_range_m < need:
            sonar = replace(sonar, max_range_m=need)
    if mapping.local_radius_m < sonar.max_range_m + 5.0:
        # the local map must hold the cells of everything the sonar reaches
        mapping = replace(mapping, local_radius_m=float(np.ceil(sonar.max_range_m + 5.0)))
    return Mission(
        name=name,
        type="coverage",
        seed=0,
        origin=np.asarray(bathy.origin, dtype=float),
        crs=bathy.crs,
        plan=cplan,
        world=WorldConfig(source=source, z_is_depth=z_is_depth, file_frame=file_frame),
        sonar=sonar,
        mapping=mapping,
        control=control,
    )


def mission_text(mission: Mission, comments: Mapping[str, str] | None = None) -> str:
    """``mission.yaml`` text: the sections by :func:`dump_mission` (with ``comments`` on
    overridden keys), then the plan written by :func:`~auvcover.planning.io.plan_yaml_text`
    (fast on large plans)."""
    head = dump_mission(replace(mission, plan=None), comments)
    return head + (plan_yaml_text(mission.plan) if mission.plan is not None else "")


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


def planning_prior(truth: Bathymetry, mission: Mission) -> Bathymetry:
    """The bathymetry to plan on: the file itself, or, when the mission's ``world.prior``
    (``--set world.prior.*``) makes the prior differ from the truth, the degraded prior that
    ``run`` builds from the same file with the world generator of the mission's seed. The
    plan is made on the inaccurate prior and flown in the truth, as in the paper; the file
    stays the mission's true world."""
    if mission.world.prior.exact:
        return truth
    from ..bathymetry import degrade
    from ..sim.runner import component_rngs

    return degrade(truth, mission.world.prior, component_rngs(mission.seed)["world"])


#: planning work above which ``plan`` refuses before slicing: levels × the data's horizontal
#: perimeter / ``transit_step_m`` (the seabed and transit checks sample every path at that
#: step). The 1000 × 1000 m benchmark grid at 20 levels is 1.6·10⁵; a pier scaled ×100
#: (260 levels, 1.4·10⁷) took 118 s on the 2-core machine, ×1000 would take hours
MAX_PLAN_WORK = 5_000_000


def check_plan_work(bathy: Bathymetry, params: PlanParams) -> None:
    """Refuse, before any slicing, a plan whose work exceeds :data:`MAX_PLAN_WORK` (a mesh
    in the wrong units, a kilometre-scale structure at a metre-scale offset), naming the
    options that reduce it."""
    from ..errors import PlanningError
    from .levels import delta_lambda, validate_params

    validate_params(params)
    step = delta_lambda(params.offset_m, params.aperture_rad, params.overlap)
    shallow, deep = bathy.depth_range_m
    if params.levels_m is not None:
        n_levels = len(params.levels_m)
    else:
        top = params.top_depth_m if params.top_depth_m is not None else shallow + 0.5 * step
        bottom = params.bottom_depth_m if params.bottom_depth_m is not None else deep
        n_levels = max(1, int((bottom - top) / step) + 1)
    (n0, e0), (n1, e1) = bathy.bounds_ne
    perimeter = 2.0 * ((n1 - n0) + (e1 - e0))
    work = n_levels * perimeter / params.transit_step_m
    if work > MAX_PLAN_WORK:
        raise PlanningError(
            f"the plan would slice {n_levels} levels Δλ = {step:.3g} m apart over "
            f"{n1 - n0:.0f} × {e1 - e0:.0f} m (work {work:.2g} > {MAX_PLAN_WORK:.0e}): a "
            "structure this large for this offset takes hours",
            where="--offset-m",
            hint="check the file's units, raise --offset-m, or restrict the levels with "
            "--top-depth-m/--bottom-depth-m or --levels-m",
        )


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
    validated before the bathymetry is read.
    """
    from ..bathymetry import load

    check_distinct_outputs({"--output": output, "--plot": plot, "--geojson": geojson})
    keep = {"inputs": (source,), "special": True}
    mission_path = check_output_path(output, "--output", **keep)
    plot_path = check_output_path(plot, "--plot", **keep) if plot else None
    geojson_path = check_output_path(geojson, "--geojson", **keep) if geojson else None
    base = Mission()
    if overrides:  # fail on a bad --set before the (possibly long) planning
        base = apply_overrides(Mission(), overrides, check_range=False)[0]
        if base.world.source != Mission().world.source:  # run would fail on a bad one
            folder = mission_path.resolve().parent
            check_world_source(replace(base, base_dir=folder), "--set world.source")
    bathy = planning_prior(load(source, z_is_depth=z_is_depth, file_frame=file_frame), base)
    check_plan_work(bathy, params)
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
        from ..report.plan_plot import plot_plan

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
