"""The ``auvcover`` command line: parse, call the library, show results, exit.

Nothing is computed here. Known errors (:class:`~auvcover.errors.AuvcoverError`) become one
line on stderr and their exit code; see ``docs/cli.md`` for the exit codes.
"""

from __future__ import annotations

import functools
import json
import os
import sys
import traceback
from collections.abc import Callable
from typing import Any

import typer
from rich.console import Console
from rich.markup import escape

from . import __version__
from .errors import EXIT_INTERNAL, AuvcoverError

app = typer.Typer(
    name="auvcover",
    help="Coverage planning and profile following for close-proximity AUV inspection.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # help texts carry units in brackets ("[m]"): not rich markup tags
    rich_markup_mode=None,
)
#: human-readable output goes to stderr so that --json stdout stays clean
console = Console(stderr=True)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"auvcover {__version__}")
        raise typer.Exit()


#: ``AUVCOVER_DEBUG=1`` (or ``--debug``) shows the traceback of an internal error
DEBUG_ENV = "AUVCOVER_DEBUG"


def _debug_enabled() -> bool:
    return os.environ.get(DEBUG_ENV, "").strip().lower() not in ("", "0", "false", "no")


def _set_debug(value: bool) -> None:
    if value:
        os.environ[DEBUG_ENV] = "1"


@app.callback()
def main(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Show the version and exit."
    ),
    debug: bool = typer.Option(
        False,
        "--debug",
        callback=_set_debug,
        is_eager=True,
        help=f"Show the full traceback of an internal error (also {DEBUG_ENV}=1); "
        "accepted after the command too.",
    ),
) -> None:
    """Coverage planning and profile following for close-proximity AUV inspection."""


def _terminate(signum: int, frame: Any) -> None:
    # SIGTERM (CI runners, containers, Dask) stops a command exactly like Ctrl-C: the run
    # closes its log as a valid MCAP and the command exits 130
    raise KeyboardInterrupt


def entry() -> None:
    """Console-script entry point.

    ``--debug`` is accepted anywhere before ``--``; SIGTERM is handled like SIGINT.
    """
    import signal

    signal.signal(signal.SIGTERM, _terminate)
    argv = sys.argv[1:]
    end = argv.index("--") if "--" in argv else len(argv)
    if "--debug" in argv[:end]:
        argv = [a for i, a in enumerate(argv) if not (i < end and a == "--debug")]
        os.environ[DEBUG_ENV] = "1"
    app(args=argv, prog_name="auvcover")


def _where(exc: BaseException) -> str:
    """``file:line`` of the innermost auvcover frame of ``exc``'s traceback, or ''."""
    here = os.path.dirname(os.path.abspath(__file__))
    top = os.path.dirname(here)
    where = ""
    for frame in traceback.extract_tb(exc.__traceback__):
        path = os.path.abspath(frame.filename)
        if path.startswith(here + os.sep):
            where = f"{os.path.relpath(path, top)}:{frame.lineno}"
    return where


def internal_error_line(stage: str, exc: BaseException) -> str:
    """The one line an unexpected exception becomes (without the ``error:`` prefix)."""
    message = " ".join(str(exc).split()) or "(no message)"
    if len(message) > 300:
        message = message[:297] + "..."
    where = _where(exc)
    at = f" at {where}" if where else ""
    return (
        f"internal error in {stage}{at}: {type(exc).__name__}: {message} "
        f"(a bug in auvcover, not in your input; rerun with --debug for the traceback)"
    )


def _is_cli_exit(exc: BaseException) -> bool:
    """Whether ``exc`` is typer's/click's own exit, abort or usage error (not a bug).

    typer 0.29 vendors click as ``typer._click``; older releases raise click's classes.
    """
    if isinstance(exc, (typer.Exit, typer.Abort)):
        return True
    return any(
        c.__name__ in ("Exit", "Abort", "ClickException")
        and c.__module__.split(".")[0] in ("click", "typer")
        for c in type(exc).__mro__
    )


def handle_errors(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Turn every exception into one line on stderr and its exit code.

    Library errors (:class:`AuvcoverError`) exit with their own code; Ctrl-C and SIGTERM
    with 130; anything else is a bug: one line naming the command and the innermost
    auvcover frame, exit :data:`~auvcover.errors.EXIT_INTERNAL` (70), and the traceback
    only with ``--debug`` / ``AUVCOVER_DEBUG=1``. Outputs are written atomically, so a
    failed command leaves no partial output.
    """
    stage = fn.__name__.removesuffix("_cmd").replace("_", "-")

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except AuvcoverError as exc:
            console.print(
                f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True
            )
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            console.print("[bold red]interrupted[/]")
            raise typer.Exit(130) from None
        except Exception as exc:  # noqa: BLE001 - the one place a bug becomes one line
            if _is_cli_exit(exc):
                raise
            if _debug_enabled():
                console.print_exception()
            console.print(
                f"[bold red]error:[/] {escape(internal_error_line(stage, exc))}",
                highlight=False,
                soft_wrap=True,
            )
            raise typer.Exit(EXIT_INTERNAL) from None

    return wrapper


def emit_json(doc: Any) -> None:
    """Print ``doc`` as JSON on stdout (the only thing --json writes there)."""
    sys.stdout.write(json.dumps(doc, indent=2, sort_keys=False) + "\n")
    sys.stdout.flush()


@app.command("plan")
@handle_errors
def plan_cmd(
    bathy: str = typer.Argument(
        ..., help="Prior bathymetry (.xyz .asc .tif .stl .ply .obj .off) or builtin:NAME."
    ),
    output: str = typer.Option("mission.yaml", "-o", "--output", help="Mission file to write."),
    offset_m: float = typer.Option(
        5.0, "--offset-m", help="Ω, distance kept from the structure [m]."
    ),
    aperture_deg: float = typer.Option(
        60.0, "--aperture-deg", help="α, imaging sensor aperture [deg]."
    ),
    overlap: float = typer.Option(
        0.0, "--overlap", help="Footprint overlap between levels, in [0, 1)."
    ),
    levels_m: str | None = typer.Option(
        None, "--levels-m", help="Explicit level depths, comma-separated [m], e.g. 33,31."
    ),
    top_depth_m: float | None = typer.Option(
        None,
        "--top-depth-m",
        help="Shallowest level [m] (default: half a footprint under the shallowest data).",
    ),
    bottom_depth_m: float | None = typer.Option(
        None,
        "--bottom-depth-m",
        help="Deepest level bound [m] (default: deepest level with a closed loop).",
    ),
    launch_n_m: float | None = typer.Option(
        None,
        "--launch-n-m",
        help="Launch point north, local [m] (default: above the deepest point).",
    ),
    launch_e_m: float | None = typer.Option(
        None, "--launch-e-m", help="Launch point east, local [m]."
    ),
    order: str = typer.Option(
        "deepest-first", "--order", help="Level order: deepest-first or shallowest-first."
    ),
    edge_order: str = typer.Option(
        "greedy-2opt", "--edge-order", help="Order within a level: greedy-2opt or greedy."
    ),
    z_is_depth: bool = typer.Option(
        False, "--z-is-depth", help="The file's z is depth (positive down)."
    ),
    file_frame: str = typer.Option(
        "enu",
        "--file-frame",
        help="File axes: enu (x east, y north) or ned (x north, y east, z down).",
    ),
    sonar_max_range_m: float | None = typer.Option(
        None, "--sonar-max-range-m", help="Sonar maximum range written to the mission [m]."
    ),
    seabed_clearance_m: float | None = typer.Option(
        None,
        "--seabed-clearance-m",
        help="A path should stay this far from the seabed under and beside it [m] "
        "(default 1.25: the hull's half height, the safety margin and 0.25 m for the "
        "follower's tracking); 0: no check.",
    ),
    max_seabed_fraction: float | None = typer.Option(
        None,
        "--max-seabed-fraction",
        help="Drop a path closer than the seabed clearance over more than this fraction of "
        "its length (default 0.05; 0: any part). A smaller fraction is only reported.",
    ),
    plot: str | None = typer.Option(
        None, "--plot", help="Write the plan figure (top and side view), e.g. plan.png."
    ),
    geojson: str | None = typer.Option(
        None, "--geojson", help="Write the plan as GeoJSON in the source CRS."
    ),
    json_out: bool = typer.Option(
        False, "--json", help="Print a JSON summary to stdout (and nothing else there)."
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary table."),
    name: str | None = typer.Option(
        None, "--name", help="Mission name (default: the bathymetry file's stem)."
    ),
    sets: list[str] | None = typer.Option(
        None,
        "--set",
        help="Set a mission value, KEY=VALUE (repeatable), e.g. sonar.step_deg=0.9; "
        "a trailing '# reason' is written as a YAML comment on that key.",
    ),
) -> None:
    """Plan Δλ-spaced cross-section loops with ordered start points and write mission.yaml."""
    import numpy as np
    from rich.table import Table

    from .errors import PlanningError
    from .planning.export import plan_file, plan_summary
    from .planning.types import PlanParams

    levels = None
    if levels_m is not None:
        try:
            levels = tuple(float(v) for v in levels_m.split(",") if v.strip())
        except ValueError:
            raise PlanningError(
                f"expected comma-separated depths in metres, got {levels_m!r}", where="--levels-m"
            ) from None
    if (launch_n_m is None) != (launch_e_m is None):
        raise PlanningError(
            "give both --launch-n-m and --launch-e-m, or neither", where="--launch-n-m"
        )
    if file_frame not in ("enu", "ned"):
        raise PlanningError(f"expected enu or ned, got {file_frame!r}", where="--file-frame")
    params = PlanParams(
        offset_m=offset_m,
        aperture_rad=float(np.radians(aperture_deg)),
        overlap=overlap,
        levels_m=levels,
        top_depth_m=top_depth_m,
        bottom_depth_m=bottom_depth_m,
        launch_ne_m=None if launch_n_m is None else (launch_n_m, launch_e_m),
        order=order,
        edge_order=edge_order,
        **{
            k: v
            for k, v in (
                ("seabed_clearance_m", seabed_clearance_m),
                ("max_seabed_fraction", max_seabed_fraction),
            )
            if v is not None
        },
    )
    if edge_order not in ("greedy-2opt", "greedy"):
        raise PlanningError(
            f"expected greedy-2opt or greedy, got {edge_order!r}", where="--edge-order"
        )
    res = plan_file(
        bathy,
        params,
        output,
        name=name,
        z_is_depth=z_is_depth,
        file_frame=file_frame,
        plot=plot,
        geojson=geojson,
        sonar_max_range_m=sonar_max_range_m,
        overrides=sets or (),
    )
    cp = res.plan
    if json_out:
        emit_json(plan_summary(cp, str(res.mission_path)))
    if quiet:
        return
    table = Table(
        title=f"auvcover plan: Ω = {offset_m:g} m, α = {aperture_deg:g}°, Δλ = {cp.delta_lambda_m:.2f} m"
    )
    for col in (
        "#",
        "level",
        "depth [m]",
        "edges (closed/open)",
        "path",
        "length [m]",
        "start n, e [m]",
        "transit",
    ):
        table.add_column(col, justify="right")
    for i, (lp, t) in enumerate(zip(cp.loops, cp.transits, strict=True)):
        c, o = cp.edge_counts[lp.level_index] if lp.level_index < len(cp.edge_counts) else (0, 0)
        table.add_row(
            str(i + 1),
            str(lp.level_index + 1),
            f"{lp.depth_m:.2f}",
            f"{c}/{o}",
            "closed" if lp.closed else "open",
            f"{lp.length_m:.1f}",
            f"{lp.start[0]:.1f}, {lp.start[1]:.1f}",
            f"{t.resolution} {t.length_m:.1f} m",
        )
    console.print(table)
    console.print(
        f"total {cp.total_path_m:.0f} m, about {cp.estimated_duration_s / 60:.1f} min; "
        f"mission: {escape(str(res.mission_path))}",
        highlight=False,
    )
    for path in (res.plot_path, res.geojson_path):
        if path is not None:
            console.print(f"wrote {escape(str(path))}", highlight=False)
    for msg in cp.dropped:
        console.print(f"[yellow]dropped:[/] {escape(msg)}", highlight=False)
    for msg in cp.warnings:
        console.print(f"[yellow]warning:[/] {escape(msg)}", highlight=False)


def _run_verdict(res: Any) -> str:
    """One phrase for a run's outcome; contact with the structure comes first."""
    contact = f"{res.collisions} collision(s) with the structure" if res.collisions else ""
    if res.aborted:
        return f"aborted: {res.reason}" + (f"; {contact}" if contact else "")
    return f"completed with contact: {contact}" if contact else "completed"


@app.command("run")
@handle_errors
def run_cmd(
    mission: str = typer.Argument(
        ..., help="mission.yaml (written by `auvcover plan`, or a transect)."
    ),
    output: str = typer.Option("log.mcap", "-o", "--output", help="MCAP log to write."),
    seed: int | None = typer.Option(
        None, "--seed", help="Override the mission's seed (same seed ⇒ same log)."
    ),
    duration_s: float | None = typer.Option(
        None, "--duration-s", help="Stop after this much simulated time [s]."
    ),
    json_out: bool = typer.Option(
        False, "--json", help="Print the result as JSON to stdout (and nothing else there)."
    ),
    quiet: bool = typer.Option(
        False, "--quiet", "-q", help="No progress bar and no summary table."
    ),
    map_out: str | None = typer.Option(
        None, "--map-out", help="Also write the final local OctoMap as .bt (octovis, ROS)."
    ),
    sets: list[str] | None = typer.Option(
        None,
        "--set",
        help="Override a mission value for this run, KEY=VALUE (repeatable), "
        "e.g. --set sonar.step_deg=0.9 --set current.gust_mps=0.05.",
    ),
) -> None:
    """Fly a mission in the simulator and record everything to an MCAP log (Foxglove-ready).

    Exit codes: 0 the mission completed (all loops) without contact, 4 it completed but the
    hull touched the structure, 3 it was aborted (timeout, loops not completed, --duration-s
    reached), 2 bad input. Ctrl-C and SIGTERM still leave a valid log.
    """
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
    from rich.table import Table

    from .errors import EXIT_ABORTED, EXIT_CONTACT, MissionError
    from .fileio import check_output_path
    from .mission.schema import apply_overrides, load_mission
    from .recording import Recorder
    from .sim.runner import run

    if duration_s is not None and not duration_s > 0:
        raise MissionError(f"expected a positive duration, got {duration_s}", where="--duration-s")
    if seed is not None and seed < 0:
        raise MissionError(f"expected a non-negative seed, got {seed}", where="--seed")
    m = load_mission(mission)
    if sets:
        m, _ = apply_overrides(m, sets)
    check_output_path(output, "-o")
    if map_out is not None:
        check_output_path(map_out, "--map-out")
    show = not (quiet or json_out)
    bar = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.fields[sim]}"),
        TextColumn("loops {task.fields[loops]}"),
        TextColumn("{task.fields[state]}"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
        disable=not show,
    )
    with bar:
        task = bar.add_task(m.name, total=None, sim="loading world", loops="-", state="")

        def progress(t: float, expected: float, done: int, planned: int, state: str) -> None:
            total = max(expected, t) if expected > 0 else None
            bar.update(
                task,
                completed=t,
                total=total,
                sim=f"{t / 60:.1f} min sim",
                loops=f"{done}/{planned}",
                state=state,
            )

        res = run(
            m,
            Recorder(output),
            seed=seed,
            duration_s=duration_s,
            progress=progress,
            map_path=map_out,
        )
    if json_out:
        emit_json(res.to_dict())
    elif not quiet:
        table = Table(title=f"auvcover run: {m.name} (seed {res.seed})", show_header=False)
        table.add_column("figure")
        table.add_column("value", justify="right")

        def metres(x: float) -> str:
            return "n/a" if x != x else f"{x:.2f} m"

        rows = [
            ("loops completed / planned", f"{res.completed_loops} / {res.planned_loops}"),
            ("simulated time", f"{res.sim_time_s:.0f} s ({res.sim_time_s / 60:.1f} min)"),
            ("wall time", f"{res.wall_time_s:.1f} s"),
            ("real-time factor", f"{res.real_time_factor:.0f}×"),
            ("true distance error RMS", metres(res.rms_true_error_m)),
            ("true distance error max", metres(res.max_true_error_m)),
            ("estimated distance error RMS", metres(res.rms_est_error_m)),
            ("collisions / near misses", f"{res.collisions} / {res.near_misses}"),
            (
                "90° turns / recoveries / ceiling turns",
                f"{res.turn90} / {res.recoveries} / {res.ceiling_turns}",
            ),
            ("result", _run_verdict(res)),
            ("log", f"{res.log} ({res.log_bytes / 1e6:.1f} MB)"),
        ]
        for label, value in rows:
            table.add_row(label, value)
        if res.collisions:
            # a touched structure is the first thing a pilot must read, not a table row
            console.print(f"[bold red]{escape(_run_verdict(res))}[/]", highlight=False)
        console.print(table)
    if res.aborted:
        raise typer.Exit(EXIT_ABORTED)
    if res.collisions:
        raise typer.Exit(EXIT_CONTACT)


@app.command("report")
@handle_errors
def report_cmd(
    log: str = typer.Argument(..., help="log.mcap written by `auvcover run`."),
    output: str = typer.Option(
        "report", "-o", "--output", help="Output folder (created if its parent exists)."
    ),
    json_out: bool = typer.Option(
        False, "--json", help="Print report.json to stdout (and nothing else there)."
    ),
    fmt: str = typer.Option("png", "--format", help="Figure format: png, svg or pdf."),
    fail_if: list[str] | None = typer.Option(  # noqa: B008 - typer declares options this way
        None,
        "--fail-if",
        help="Exit 1 when EXPR holds, e.g. 'true_distance_error_m.max>1.5' (repeatable).",
    ),
    world: str | None = typer.Option(
        None,
        "--world",
        help="True world file or builtin:NAME (default: the mesh recorded in the log).",
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary table."),
) -> None:
    """Error statistics, coverage of the true surface and figures of a recorded mission.

    Writes report.json, one figure per plot and a self-contained report.html into the
    output folder. Exit codes: 0 ok, 1 a --fail-if gate holds, 2 bad input.
    """
    from rich.table import Table
    from rich.text import Text

    from .errors import EXIT_GATE_FAILED
    from .report import evaluate_gates, parse_gate
    from .report.html import headline_rows, report_notes
    from .report.output import _clean, report_log_file

    fail_if = list(fail_if or [])
    for expr in fail_if:
        parse_gate(expr)  # syntax errors before any work
    rep, paths, source = report_log_file(log, output, fmt, world=world)
    doc = _clean(rep.to_dict())
    results = evaluate_gates(doc, fail_if)
    if json_out:
        emit_json(doc)
    elif not quiet:
        table = Table(title=f"auvcover report: {log}", show_header=False)
        table.add_column("figure")
        table.add_column("value", justify="right")
        for label, value in headline_rows(doc):
            table.add_row(Text(label), Text(value))
        console.print(table)
        for note in report_notes(doc):
            console.print(Text(f"note: {note}"))
        console.print(f"world: {escape(str(source))}")
        console.print(f"report: {escape(str(paths['html']))}")
    failed = [r for r in results if r.failed]
    for r in results:
        if not quiet or r.failed:
            mark = "[bold red]FAILED[/]" if r.failed else "[green]passed[/]"
            console.print(f"gate {mark}: ", Text(r.describe()), sep="", highlight=False)
    if failed:
        raise typer.Exit(EXIT_GATE_FAILED)


@app.command("demo")
@handle_errors
def demo_cmd(
    output: str = typer.Option(
        "auvcover-demo", "-o", "--output", help="Folder for the mission, log and report."
    ),
    seed: int = typer.Option(0, "--seed", help="Mission seed."),
    duration_s: float | None = typer.Option(
        None,
        "--duration-s",
        help="Stop the simulated mission after this long [s] (loops then incomplete).",
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Only print where the report is."),
    json_out: bool = typer.Option(
        False,
        "--json",
        help="Print the paths, the run result and the headline figures as JSON to stdout.",
    ),
) -> None:
    """Plan, run and report the embedded seamount (Ω 5 m, levels 33 and 31 m) end to end.

    Writes mission.yaml, plan.png, log.mcap and report/ into the output folder.
    """
    from .demo import run_demo

    def progress(stage: str) -> None:
        if not (quiet or json_out):
            console.print(f"[bold]{escape(stage)}[/]")

    result = run_demo(output, seed=seed, duration_s=duration_s, progress=progress)
    if json_out:
        emit_json(
            {
                "out_dir": str(result.out_dir),
                "mission": str(result.mission_path),
                "log": str(result.log_path),
                "report_html": str(result.report_html),
                "report_json": str(result.report_json),
                "run": result.run.to_dict(),
                "headline": dict(result.headline),
            }
        )
        return
    if not quiet:
        for label, value in result.headline:
            console.print(f"  {label}: {value}", markup=False, highlight=False)
    typer.echo(f"report: {result.report_html}")


world_app = typer.Typer(
    help="Make world files: seeded random structures like real survey sites.",
    no_args_is_help=True,
    rich_markup_mode=None,
)
app.add_typer(world_app, name="world")


@world_app.command("generate")
@handle_errors
def world_generate_cmd(
    kind: str = typer.Argument(..., help="Structure kind: wreck, reef, breakwater or pilings."),
    seed: int = typer.Option(
        0, "--seed", help="World seed (same seed ⇒ same file, byte for byte)."
    ),
    output: str = typer.Option(
        "world.ply", "-o", "--output", help="Mesh file to write (.ply .stl .obj .off)."
    ),
    seabed_depth_m: float = typer.Option(20.0, "--seabed-depth-m", help="Seabed depth [m]."),
    roughness_m: float | None = typer.Option(
        None,
        "--roughness-m",
        help="RMS roughness of the walls [m] (default per kind: wreck 0.15, reef 0.3, "
        "breakwater 0.2, pilings 0.08).",
    ),
    json_out: bool = typer.Option(
        False, "--json", help="Print a JSON summary to stdout (and nothing else there)."
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary."),
) -> None:
    """Generate a random structure on its own ragged patch of seabed, like a photogrammetry
    mesh (rough, holed, not watertight), in x east, y north, z elevation: `auvcover plan`
    reads it with its default options."""
    from pathlib import Path

    from .bathymetry import structures
    from .fileio import atomic_write_bytes, check_output_path

    suffix = Path(output).suffix
    structures.check_suffix(suffix, "-o")  # bad paths fail before the work
    check_output_path(output, "-o")
    mesh = structures.generate(kind, seed, seabed_depth_m=seabed_depth_m, roughness_m=roughness_m)
    atomic_write_bytes(output, structures.export_bytes(mesh, suffix, "-o"), "-o")
    s = structures.summarize(mesh)
    if json_out:
        emit_json({"kind": kind, "seed": seed, "output": output, **s.to_dict()})
    if quiet or json_out:
        return
    (x0, y0, z0), (x1, y1, z1) = s.bounds_m
    console.print(
        f"{kind} seed {seed}: {s.triangles} triangles, bounds x {x0:.1f}…{x1:.1f}, "
        f"y {y0:.1f}…{y1:.1f}, z {z0:.1f}…{z1:.1f} m, {s.holes} holes "
        f"({s.boundary_edges} boundary edges), watertight: {'yes' if s.watertight else 'no'}; "
        f"wrote {escape(output)}",
        highlight=False,
    )
