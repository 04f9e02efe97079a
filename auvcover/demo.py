"""``auvcover demo``: the paper's seamount experiment (§7) end to end, with library calls.

plan (the seamount bathymetry, Ω = 5 m, levels 33 m and 31 m: 5 m and 3 m below the 28 m
summit, camera α = 60°) → ``mission.yaml`` and ``plan.png`` → run (simulated, ``log.mcap``) →
report (``report/report.html``). The bathymetry is ``bathymetry/seamount.xyz`` of a source
checkout, else the identical embedded ``builtin:seamount``.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["DEMO_OFFSET_M", "DEMO_LEVELS_M", "DemoResult", "demo_source", "run_demo"]

#: Ω of the paper's seamount run [m]
DEMO_OFFSET_M = 5.0
#: loop depths of the paper's seamount run [m]
DEMO_LEVELS_M = (33.0, 31.0)
DEMO_APERTURE_DEG = 60.0


@dataclass(frozen=True, eq=False)
class DemoResult:
    """Where the demo wrote its files, and its headline figures."""

    out_dir: Path
    mission_path: Path
    log_path: Path
    report_html: Path
    report_json: Path
    run: Any
    doc: dict[str, Any]
    headline: list[tuple[str, str]]


def demo_source() -> str:
    """``bathymetry/seamount.xyz`` beside the package in a checkout, else ``builtin:seamount``."""
    path = Path(__file__).resolve().parents[1] / "bathymetry" / "seamount.xyz"
    return str(path) if path.is_file() else "builtin:seamount"


def run_demo(
    out_dir: str | os.PathLike[str],
    *,
    seed: int = 0,
    duration_s: float | None = None,
    progress: Callable[[str], None] | None = None,
    run_progress: Callable[[float, float, int, int, str], None] | None = None,
) -> DemoResult:
    """Plan, run and report the seamount into ``out_dir`` (created if its parent exists).

    ``duration_s`` stops the simulated mission early (for a quick look; the report then
    shows the loops not completed). ``progress`` gets one line per stage; ``run_progress``
    is the runner's callback during the flight (simulated time [s], expected duration [s],
    loops done, loops planned, executor state).
    """
    from .mission.schema import load_mission
    from .online import run
    from .planfile import plan_file
    from .planning.types import PlanParams
    from .recording import Recorder
    from .report.html import headline_rows
    from .report.output import _clean, prepare_output_dir, report_log_file

    say = progress or (lambda _msg: None)
    out = prepare_output_dir(out_dir)
    params = PlanParams(
        offset_m=DEMO_OFFSET_M,
        aperture_rad=float(np.radians(DEMO_APERTURE_DEG)),
        levels_m=DEMO_LEVELS_M,
    )
    source = demo_source()
    say(
        f"plan: {source}, Ω = {DEMO_OFFSET_M:g} m, levels {', '.join(f'{d:g}' for d in DEMO_LEVELS_M)} m"
    )
    planned = plan_file(
        source, params, out / "mission.yaml", name="seamount-demo", plot=out / "plan.png"
    )
    mission = load_mission(planned.mission_path)
    say(f"run: {len(mission.plan.loops)} loops, seed {seed}")
    log_path = out / "log.mcap"
    result = run(
        mission, Recorder(log_path), seed=seed, duration_s=duration_s, progress=run_progress
    )
    say(
        f"run: {result.completed_loops}/{result.planned_loops} loops in {result.sim_time_s:.0f} s simulated "
        f"({result.real_time_factor:.0f}× real time)"
    )
    say("report")
    rep, paths, _source = report_log_file(log_path, out / "report", "png")
    doc = _clean(rep.to_dict())
    return DemoResult(
        out_dir=out,
        mission_path=planned.mission_path,
        log_path=log_path,
        report_html=paths["html"],
        report_json=paths["json"],
        run=result,
        doc=doc,
        headline=headline_rows(doc),
    )
