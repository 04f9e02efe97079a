"""Benchmark of `auvcover report` on a one-hour simulated log (issue 5: target ≤ 10 s, figures
included).

    /work/venv/bin/python benchmarks/bench_report.py            # seamount, simulated ≥ 1 h
    /work/venv/bin/python benchmarks/bench_report.py --synthetic # 1 h circling a cylinder, no simulator

The seamount log is the demo mission with ``executor.laps`` raised until the planned time
reaches one hour, run by ``auvcover.online.run`` (not timed); the synthetic log is
``auvcover.report.synthetic.circle_log`` written with the MCAP recorder. The timed part is
``report_log_file``: read the log, decode the embedded world mesh, statistics, coverage of
profile following and of the overhead survey, five PNG figures and report.html. Prints wall
time per stage and the peak resident memory of the process.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np


def _seamount_log(folder: Path) -> Path:
    from auvcover.demo import DEMO_LEVELS_M, DEMO_OFFSET_M, demo_source
    from auvcover.mission.schema import load_mission
    from auvcover.online import run
    from auvcover.planfile import plan_file
    from auvcover.planning.types import PlanParams
    from auvcover.recording import Recorder

    params = PlanParams(
        offset_m=DEMO_OFFSET_M, aperture_rad=float(np.radians(60.0)), levels_m=DEMO_LEVELS_M
    )
    planned = plan_file(demo_source(), params, folder / "mission.yaml", name="bench-seamount")
    mission = load_mission(planned.mission_path)
    one_lap_s = (
        sum(lp.length_m for lp in mission.plan.loops) / mission.control.horizontal.sway_speed_mps
    )
    laps = max(1, int(np.ceil(3600.0 / one_lap_s)))
    mission = replace(mission, executor=replace(mission.executor, laps=laps))
    t0 = time.perf_counter()
    res = run(mission, Recorder(folder / "log.mcap"))
    print(
        f"simulated {res.sim_time_s:.0f} s ({laps} laps per loop) in {time.perf_counter() - t0:.1f} s (not timed)"
    )
    return folder / "log.mcap"


def _synthetic_log(folder: Path) -> Path:
    from auvcover.report.synthetic import circle_log, cylinder_mesh, write_log

    radius, omega, speed = 10.0, 5.0, 0.3
    laps = 3600.0 * speed / (2 * np.pi * (radius + omega))
    log = circle_log(
        radius_m=radius,
        offset_m=omega,
        depth_m=20.0,
        laps=laps,
        speed_mps=speed,
        dt_s=0.1,
        noise_m=0.2,
        rng=np.random.default_rng(0),
        transit_s=0.0,
    )
    write_log(log, folder / "log.mcap", cylinder_mesh(radius, 10.0, 30.0, 512, 200))
    print(f"synthetic log: {len(log.t)} samples, {log.t[-1]:.0f} s")
    return folder / "log.mcap"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--synthetic",
        action="store_true",
        help="circle a cylinder instead of simulating the seamount",
    )
    args = ap.parse_args()
    from auvcover.recording import read_log
    from auvcover.report.output import report_log_file
    from auvcover.report.world import embedded_world_mesh

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        path = _synthetic_log(folder) if args.synthetic else _seamount_log(folder)
        print(f"log: {path.stat().st_size / 1e6:.1f} MB")
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        t0 = time.perf_counter()
        log = read_log(path)
        t1 = time.perf_counter()
        mesh = embedded_world_mesh(path)
        t2 = time.perf_counter()
        print(
            f"read_log {t1 - t0:.2f} s ({len(log.t)} samples), world mesh {t2 - t1:.2f} s ({len(mesh.faces)} faces)"
        )
        t3 = time.perf_counter()
        rep, paths, _ = report_log_file(path, folder / "report", "png")
        wall = time.perf_counter() - t3
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        doc = rep.doc
        print(
            f"report (read + world + coverage + figures + html): {wall:.2f} s wall (target ≤ 10 s)"
        )
        print(f"peak RSS {rss:.0f} MB (before the report {rss0:.0f} MB)")
        print(
            f"true error RMS {doc['true_distance_error_m']['rms']:.3f} m, max {doc['true_distance_error_m']['max']:.3f} m; "
            f"coverage {doc['coverage_fraction']:.3f}, overhead {doc['overhead_survey']['fraction']:.3f}"
        )


if __name__ == "__main__":
    main()
