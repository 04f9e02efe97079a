"""The ``auvcover`` command line: parse, call the library, show results, exit.

Nothing is computed here. Known errors (:class:`~auvcover.errors.AuvcoverError`) become one
line on stderr and their exit code; see ``docs/cli.md`` for the exit codes.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import sys
import traceback
from collections.abc import Callable, Iterator
from typing import Any

import typer
from rich.console import Console
from rich.markup import escape

from . import __version__
from .bathymetry.readers import FileFrame
from .bathymetry.synthetic import BUILTIN_NAMES
from .errors import EXIT_INTERNAL, AuvcoverError
from .planning.geojson import GeojsonCrs
from .planning.levels import LevelOrder
from .planning.ordering import EdgeOrder
from .recording.ros2 import RosDistro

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
#: no emoji codes: user text such as a key named ``ok:`` must print as written (``:ok:`` is
#: an emoji code); markup in user text is escaped where it is printed
console = Console(stderr=True, emoji=False)


def _classic_argument_help() -> None:
    """Name positional arguments in help by their metavar alone, as click does.

    typer 0.29 writes a required argument as ``{name}`` in the usage line and appends its
    type (``BATHY <str>``) in the Arguments list, which reads like a template left unfilled.
    """
    from typer.core import TyperArgument

    typed = TyperArgument.display_type_rich

    def usage_name(self: Any) -> str:
        name = self.display_name_raw if self.required else f"[{self.display_name_raw}]"
        return name + ("..." if self.nargs != 1 else "")

    def display_type(self: Any, ctx: Any) -> str | None:
        return None if self.metavar else typed(self, ctx)

    TyperArgument._usage_display_name = usage_name  # type: ignore[method-assign]
    TyperArgument.display_type_rich = display_type  # type: ignore[method-assign]


_classic_argument_help()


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


_BUILTINS = ", ".join(BUILTIN_NAMES)


def _say(text: str) -> None:
    """One message line; without a terminal it is not wrapped (grep, CI logs)."""
    console.print(text, highlight=False, soft_wrap=not console.is_terminal)


def _print_table(table: Any) -> None:
    """Print a rich table; without a terminal at its natural width (not cut at 80 columns)."""
    if console.is_terminal:
        console.print(table)
    else:
        natural = console.measure(table, options=console.options.update_width(10_000)).maximum
        wide = Console(file=console.file, width=max(console.width, natural), highlight=False)
        wide.print(table)


@app.command("plan")
@handle_errors
def plan_cmd(
    bathy: str = typer.Argument(
        ...,
        metavar="BATHY",
        help="Prior bathymetry (.xyz .asc .tif .stl .ply .obj .off) or builtin:NAME "
        f"(NAME: {_BUILTINS}).",
    ),
    output: str = typer.Option(
        "mission.yaml", "-o", "--output", metavar="FILE", help="Mission file to write."
    ),
    offset_m: float = typer.Option(
        5.0, "--offset-m", metavar="M", help="Ω, distance kept from the structure [m]."
    ),
    aperture_deg: float = typer.Option(
        60.0, "--aperture-deg", metavar="DEG", help="α, imaging sensor aperture [deg]."
    ),
    overlap: float = typer.Option(
        0.0, "--overlap", metavar="FRACTION", help="Footprint overlap between levels, in [0, 1)."
    ),
    levels_m: str | None = typer.Option(
        None,
        "--levels-m",
        metavar="M,M,...",
        help="Explicit level depths, comma-separated [m], e.g. 33,31.",
    ),
    top_depth_m: float | None = typer.Option(
        None,
        "--top-depth-m",
        metavar="M",
        help="Shallowest level [m] (default: half a footprint under the shallowest data).",
    ),
    bottom_depth_m: float | None = typer.Option(
        None,
        "--bottom-depth-m",
        metavar="M",
        help="Deepest level bound [m] (default: deepest level with a closed loop).",
    ),
    launch_n_m: float | None = typer.Option(
        None,
        "--launch-n-m",
        metavar="M",
        help="Launch point north, local [m] (default: above the deepest seabed seen from the surface, with open water around it).",
    ),
    launch_e_m: float | None = typer.Option(
        None, "--launch-e-m", metavar="M", help="Launch point east, local [m]."
    ),
    order: LevelOrder = typer.Option(
        LevelOrder.DEEPEST_FIRST, "--order", help="Order of the levels."
    ),
    edge_order: EdgeOrder = typer.Option(
        EdgeOrder.GREEDY_2OPT, "--edge-order", help="Order of the paths within a level."
    ),
    z_is_depth: bool = typer.Option(
        False, "--z-is-depth", help="The file's z is depth (positive down)."
    ),
    file_frame: FileFrame = typer.Option(
        FileFrame.ENU,
        "--file-frame",
        help="File axes: enu (x east, y north, z up) or ned (x north, y east, z down).",
    ),
    sonar_max_range_m: float | None = typer.Option(
        None,
        "--sonar-max-range-m",
        metavar="M",
        help="Sonar maximum range written to the mission [m].",
    ),
    seabed_clearance_m: float | None = typer.Option(
        None,
        "--seabed-clearance-m",
        metavar="M",
        help="A path should stay this far from the seabed under and beside it [m] "
        "(default 1.25: the hull's half height, the safety margin and 0.25 m for the "
        "follower's tracking); 0: no check.",
    ),
    max_seabed_fraction: float | None = typer.Option(
        None,
        "--max-seabed-fraction",
        metavar="FRACTION",
        help="Drop a path closer than the seabed clearance over more than this fraction of "
        "its length (default 0.05; 0: any part). A smaller fraction is only reported.",
    ),
    plot: str | None = typer.Option(
        None,
        "--plot",
        metavar="FILE",
        help="Write the plan figure (top and side view), e.g. plan.png.",
    ),
    geojson: str | None = typer.Option(
        None,
        "--geojson",
        metavar="FILE",
        help="Write the plan as GeoJSON (RFC 7946: WGS84 longitude/latitude; see --geojson-crs).",
    ),
    geojson_crs: GeojsonCrs = typer.Option(
        GeojsonCrs.wgs84,
        "--geojson-crs",
        help="GeoJSON coordinates: wgs84 (RFC 7946, needs the bathymetry's CRS) or source "
        "(the source projection, with a .prj beside the file).",
    ),
    json_out: bool = typer.Option(
        False, "--json", help="Print a JSON summary to stdout (and nothing else there)."
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary table."),
    verbose: bool = typer.Option(
        False, "--verbose", "-v", help="Also list every dropped piece and why."
    ),
    name: str | None = typer.Option(
        None,
        "--name",
        metavar="NAME",
        help="Mission name (default: the bathymetry file's stem).",
    ),
    sets: list[str] | None = typer.Option(
        None,
        "--set",
        metavar="KEY=VALUE",
        help="Set a mission value (repeatable), e.g. sonar.step_deg=0.9; "
        "a trailing '# reason' is written as a YAML comment on that key.",
    ),
) -> None:
    """Plan Δλ-spaced cross-section loops with ordered start points and write mission.yaml."""
    import numpy as np
    from rich.table import Table

    from .errors import PlanningError
    from .planfile import level_summaries, plan_file, plan_summary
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
    params = PlanParams(
        offset_m=offset_m,
        aperture_rad=float(np.radians(aperture_deg)),
        overlap=overlap,
        levels_m=levels,
        top_depth_m=top_depth_m,
        bottom_depth_m=bottom_depth_m,
        launch_ne_m=None if launch_n_m is None else (launch_n_m, launch_e_m),
        order=str(order.value),
        edge_order=str(edge_order.value),
        **{
            k: v
            for k, v in (
                ("seabed_clearance_m", seabed_clearance_m),
                ("max_seabed_fraction", max_seabed_fraction),
            )
            if v is not None
        },
    )
    res = plan_file(
        bathy,
        params,
        output,
        name=name,
        z_is_depth=z_is_depth,
        file_frame=str(file_frame.value),
        plot=plot,
        geojson=geojson,
        geojson_crs=geojson_crs,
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
    for col in ("#", "level", "depth [m]", "loop", "length [m]", "start n, e [m]", "transit"):
        table.add_column(col, justify="right")
    for i, (lp, t) in enumerate(zip(cp.loops, cp.transits, strict=True)):
        table.add_row(
            str(i + 1),
            str(lp.level_index + 1),
            f"{lp.depth_m:.2f}",
            "closed" if lp.closed else "open (ends at the data's edge)",
            f"{lp.length_m:.1f}",
            f"{lp.start[0]:.1f}, {lp.start[1]:.1f}",
            f"{t.resolution} {t.length_m:.1f} m",
        )
    _print_table(table)
    console.print(
        f"total {cp.total_path_m:.0f} m, about {cp.estimated_duration_s / 60:.1f} min; "
        f"mission: {escape(str(res.mission_path))}",
        highlight=False,
    )
    for path in (res.plot_path, res.geojson_path, res.prj_path):
        if path is not None:
            console.print(f"wrote {escape(str(path))}", highlight=False)
    n_dropped = 0
    for lv in level_summaries(cp):
        n_dropped += sum(lv.dropped.values())
        kept = (
            f"{len(lv.loops)} loop(s) kept ("
            + ", ".join(f"{length:.0f} m {'closed' if c else 'open'}" for length, c in lv.loops)
            + ")"
            if lv.loops
            else "no loop" + (" (no followable path)" if lv.no_path else "")
        )
        parts = [kept]
        if lv.contours is not None:
            parts.append(
                f"cross-section: {lv.contours[0]} closed, {lv.contours[1]} open contour(s)"
            )
        if lv.dropped:
            parts.append("dropped " + ", ".join(f"{n} {why}" for why, n in lv.dropped.items()))
        _say(f"level {lv.depth_m:.2f} m: " + escape("; ".join(parts)))
        if lv.largest_dropped:
            _say(f"  [yellow]why its largest piece has no loop:[/] {escape(lv.largest_dropped)}")
        if verbose:
            for msg in lv.details:
                _say(f"  [yellow]dropped:[/] {escape(msg)}")
    for msg in (m for m in cp.dropped if not m.startswith("level ")):
        _say(f"[yellow]dropped:[/] {escape(msg)}")
    if n_dropped and not verbose:
        _say(f"{n_dropped} piece(s) dropped in all; --verbose lists each and why.")
    for msg in cp.warnings:
        _say(f"[yellow]warning:[/] {escape(msg)}")


@contextlib.contextmanager
def _flight_progress(
    name: str, show: bool, *, at_once: bool = True
) -> Iterator[Callable[..., None]]:
    """A progress bar of a simulated flight; yields the runner's ``progress`` callback.

    With ``at_once`` the bar shows "loading world" until the flight starts; else it appears
    with the flight's first report (the demo plans first).
    """
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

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
        tasks = []

        def start() -> Any:
            tasks.append(bar.add_task(name, total=None, sim="loading world", loops="-", state=""))
            return tasks[0]

        if at_once:
            start()

        def progress(t: float, expected: float, done: int, planned: int, state: str) -> None:
            total = max(expected, t) if expected > 0 else None
            bar.update(
                tasks[0] if tasks else start(),
                completed=t,
                total=total,
                sim=f"{t / 60:.1f} min sim",
                loops=f"{done}/{planned}",
                state=state,
            )

        def finished() -> None:
            """Take the bar down once the flight is over (the demo goes on to its report)."""
            if tasks:
                bar.stop()

        progress.finished = finished  # type: ignore[attr-defined]
        yield progress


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
        ..., metavar="MISSION", help="mission.yaml (written by `auvcover plan`, or a transect)."
    ),
    output: str = typer.Option(
        "log.mcap", "-o", "--output", metavar="FILE", help="MCAP log to write."
    ),
    seed: int | None = typer.Option(
        None, "--seed", metavar="N", help="Override the mission's seed (same seed ⇒ same log)."
    ),
    duration_s: float | None = typer.Option(
        None, "--duration-s", metavar="S", help="Stop after this much simulated time [s]."
    ),
    json_out: bool = typer.Option(
        False, "--json", help="Print the result as JSON to stdout (and nothing else there)."
    ),
    quiet: bool = typer.Option(
        False, "--quiet", "-q", help="No progress bar and no summary table."
    ),
    map_out: str | None = typer.Option(
        None,
        "--map-out",
        metavar="FILE",
        help="Also write the final local OctoMap as .bt (octovis, ROS).",
    ),
    sets: list[str] | None = typer.Option(
        None,
        "--set",
        metavar="KEY=VALUE",
        help="Override a mission value for this run (repeatable), "
        "e.g. --set sonar.step_deg=0.9 --set current.gust_mps=0.05.",
    ),
) -> None:
    """Fly a mission in the simulator and record everything to an MCAP log (Foxglove-ready).

    Exit codes: 0 the mission completed (all loops) without contact, 4 it completed but the
    hull touched the structure, 3 it was aborted (timeout, loops not completed, --duration-s
    reached), 2 bad input. Ctrl-C and SIGTERM still leave a valid log.
    """
    from rich.table import Table

    from .errors import EXIT_ABORTED, EXIT_CONTACT, MissionError
    from .fileio import check_distinct_outputs, check_output_path
    from .mission.executor import check_run_budget
    from .mission.schema import apply_overrides, load_mission
    from .online import run
    from .recording import Recorder
    from .seeds import component_rngs
    from .sim.world import load_world

    if duration_s is not None and not duration_s > 0:
        raise MissionError(f"expected a positive duration, got {duration_s}", where="--duration-s")
    if seed is not None and seed < 0:
        raise MissionError(f"expected a non-negative seed, got {seed}", where="--seed")
    m = load_mission(mission)
    if sets:
        m, _ = apply_overrides(m, sets)
    check_run_budget(m, duration_s, f"{mission}:")
    inputs = (mission, m.world_path())
    check_distinct_outputs({"-o": output, "--map-out": map_out})
    check_output_path(output, "-o", inputs=inputs)
    if map_out is not None:
        check_output_path(map_out, "--map-out", inputs=inputs, special=True)
    show = not (quiet or json_out)
    # the world is read before the log is opened: a bad world leaves no <log>.part
    world = load_world(
        m.world, m.base_dir, component_rngs(m.seed if seed is None else seed)["world"]
    )
    with _flight_progress(escape(m.name), show) as progress:
        res = run(
            m,
            Recorder(output),
            seed=seed,
            duration_s=duration_s,
            progress=progress,
            world=world,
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
        _print_table(table)
    if res.aborted:
        raise typer.Exit(EXIT_ABORTED)
    if res.collisions:
        raise typer.Exit(EXIT_CONTACT)


@app.command("report")
@handle_errors
def report_cmd(
    log: str = typer.Argument(..., metavar="LOG", help="log.mcap written by `auvcover run`."),
    output: str = typer.Option(
        "report",
        "-o",
        "--output",
        metavar="DIR",
        help="Output folder (created if its parent exists).",
    ),
    json_out: bool = typer.Option(
        False, "--json", help="Print report.json to stdout (and nothing else there)."
    ),
    fmt: str = typer.Option(
        "png", "--format", metavar="png|svg|pdf", help="Figure format: png, svg or pdf."
    ),
    fail_if: list[str] | None = typer.Option(  # noqa: B008 - typer declares options this way
        None,
        "--fail-if",
        metavar="EXPR",
        help="Exit 1 when EXPR holds, e.g. 'true_distance_error_m.max>1.5' (repeatable).",
    ),
    world: str | None = typer.Option(
        None,
        "--world",
        metavar="WORLD",
        help=f"True world file or builtin:NAME (NAME: {_BUILTINS}; default: the mesh "
        "recorded in the log).",
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary table."),
    recover: bool = typer.Option(
        False,
        "--recover",
        help="Read what is intact of a damaged or truncated log (e.g. the .part left by a "
        "crash) and say what was skipped.",
    ),
) -> None:
    """Error statistics, coverage of the true surface and figures of a recorded mission.

    Writes report.json, one figure per plot and a self-contained report.html into the
    output folder, all together and only on success. Exit codes: 0 ok, 1 a --fail-if gate
    holds, 2 bad input (a damaged log included: see --recover).
    """
    from rich.table import Table
    from rich.text import Text

    from .errors import EXIT_GATE_FAILED
    from .report import evaluate_gates, parse_gate
    from .report.html import headline_rows, report_notes
    from .report.output import (
        _clean,
        build_log_report,
        check_format,
        check_report_dir,
        write_report,
    )

    fail_if = list(fail_if or [])
    for expr in fail_if:
        parse_gate(expr)  # syntax errors before any work
    check_format(fmt)
    check_report_dir(output)
    rep, source, recovery = build_log_report(log, world=world, recover=recover)
    results = evaluate_gates(_clean(rep.to_dict()), fail_if)  # unevaluable: nothing written
    paths = write_report(rep, output, fmt, gates=fail_if)
    doc = _clean(rep.to_dict())  # with the verdict
    if recovery is not None:
        console.print(Text(f"recovered: {recovery.describe()}"), highlight=False)
    if json_out:
        emit_json(doc)
    elif not quiet:
        table = Table(title=f"auvcover report: {log}", show_header=False)
        table.add_column("figure")
        table.add_column("value", justify="right")
        for label, value in headline_rows(doc):
            table.add_row(Text(label), Text(value))
        _print_table(table)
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


@app.command("export-ros2")
@handle_errors
def export_ros2_cmd(
    log: str = typer.Argument(..., metavar="LOG", help="log.mcap written by `auvcover run`."),
    output: str = typer.Option(
        ..., "-o", "--output", metavar="DIR", help="ROS 2 bag folder to create (must not exist)."
    ),
    distro: RosDistro = typer.Option(
        RosDistro.humble, "--distro", help="ROS 2 release whose message definitions to write."
    ),
    json_out: bool = typer.Option(
        False, "--json", help="Print the bag path and message counts as JSON to stdout."
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary."),
) -> None:
    """Write a ROS 2 bag (MCAP storage) of a log: /tf, odometry, sonar scans, map cloud and
    the world and plan as markers, for `ros2 bag play`, RViz and other ROS tools."""
    from .recording.ros2 import export_ros2

    res = export_ros2(log, output, distro=distro)
    if json_out:
        emit_json({"bag": str(res.path), "distro": str(distro), "messages": res.counts})
    elif not quiet:
        counts = ", ".join(f"{t} {n}" for t, n in res.counts.items())
        console.print(
            f"wrote {escape(str(res.path))} ({distro}): {escape(counts)}", highlight=False
        )


@app.command("recover")
@handle_errors
def recover_cmd(
    log: str = typer.Argument(
        ..., help="Damaged or truncated MCAP log, e.g. log.mcap.part left by a killed run."
    ),
    output: str = typer.Option(..., "-o", "--output", help="Valid, indexed MCAP log to write."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary line."),
) -> None:
    """Rewrite the readable chunks of a damaged or truncated log into a valid, indexed MCAP.

    Chunks whose CRC fails are skipped; reading stops at a partial record (the end of a
    killed run's .part). Exit codes: 0 written, 2 nothing readable or bad paths.
    """
    from .recording import recover_log

    rec = recover_log(log, output)
    if not quiet:
        console.print(f"wrote {escape(output)}: {escape(rec.describe())}", highlight=False)


@app.command("demo")
@handle_errors
def demo_cmd(
    output: str = typer.Option(
        "auvcover-demo",
        "-o",
        "--output",
        metavar="DIR",
        help="Folder for the mission, log and report.",
    ),
    seed: int = typer.Option(0, "--seed", metavar="N", help="Mission seed."),
    duration_s: float | None = typer.Option(
        None,
        "--duration-s",
        metavar="S",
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

    with _flight_progress("flying", not (quiet or json_out), at_once=False) as flight:

        def progress(stage: str) -> None:
            flight.finished()  # a stage after the flight ends its bar
            if not (quiet or json_out):
                console.print(f"[bold]{escape(stage)}[/]")

        result = run_demo(
            output, seed=seed, duration_s=duration_s, progress=progress, run_progress=flight
        )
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


@app.command("sweep")
@handle_errors
def sweep_cmd(
    missions: list[str] | None = typer.Argument(  # noqa: B008 - typer declares arguments this way
        None,
        metavar="[MISSION]...",
        help="Mission files flown as they are (plan included); optional with --worlds.",
    ),
    worlds: list[str] | None = typer.Option(  # noqa: B008
        None,
        "--worlds",
        help="Worlds planned with the plan options first (repeatable): generate:KIND:SEEDS "
        "(e.g. generate:wreck:0-49), file:PATH or builtin:NAME.",
    ),
    seeds: str | None = typer.Option(
        None, "--seeds", help="Run seeds, e.g. 0-99 or 0-9,20 (default: each mission's seed)."
    ),
    sets: list[str] | None = typer.Option(  # noqa: B008
        None,
        "--set",
        help="Mission values to sweep, KEY=V1,V2,... (repeatable; the grid is every "
        "combination), e.g. current.gust_mps=0,0.05,0.1.",
    ),
    plan_sets: list[str] | None = typer.Option(  # noqa: B008
        None,
        "--plan-set",
        help="Plan options of the --worlds, KEY=V1,V2,... with KEY an `auvcover plan` option "
        "in snake case, e.g. offset_m=3,5 (repeatable; part of the grid).",
    ),
    duration_s: float | None = typer.Option(
        None, "--duration-s", help="Stop every run after this much simulated time [s]."
    ),
    output: str = typer.Option(
        "sweep",
        "-o",
        "--output",
        help="Campaign folder (created if its parent exists): runs.parquet, runs.csv, "
        "summary.json, sweep.html, worlds/.",
    ),
    workers: int | None = typer.Option(
        None, "--workers", help="Local worker processes (default: all cores)."
    ),
    scheduler: str | None = typer.Option(
        None,
        "--scheduler",
        help="Run on an existing Dask cluster, e.g. tcp://HOST:8786 (its workers must see "
        "the same files at the same paths).",
    ),
    resume: bool = typer.Option(
        False, "--resume", help="Continue the campaign in -o: runs already finished are skipped."
    ),
    overwrite: bool = typer.Option(
        False, "--overwrite", help="Start again over an existing results table in -o."
    ),
    keep_logs: bool = typer.Option(
        False, "--keep-logs", help="Keep every run's MCAP log in -o/logs (the log column)."
    ),
    fail_if: list[str] | None = typer.Option(  # noqa: B008
        None,
        "--fail-if",
        help="Exit 1 when EXPR holds for the summary, e.g. 'collision_runs>0' or "
        "'true_max_m.max>3' (repeatable).",
    ),
    json_out: bool = typer.Option(
        False, "--json", help="Print summary.json to stdout (and nothing else there)."
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar and no summary."),
) -> None:
    """Fly a Monte-Carlo campaign: worlds × plan options × --set grid × seeds, on Dask.

    One row per run in runs.parquet and runs.csv (with the `auvcover run` command that
    reproduces it), written as runs finish; summary.json and sweep.html at the end. A run
    that fails is a row with its error. Exit codes: 0 ok, 1 a --fail-if gate holds, 2 bad
    input, 130 interrupted (finished rows kept: continue with --resume).
    """
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.table import Table
    from rich.text import Text

    from .errors import EXIT_GATE_FAILED
    from .report import evaluate_gates, parse_gate
    from .sweep import build_campaign, run_campaign, write_outputs
    from .sweep.html import summary_rows

    gates = list(fail_if or [])
    for expr in gates:
        parse_gate(expr)  # syntax errors before any work
    campaign = build_campaign(
        missions or [],
        worlds or [],
        seeds=seeds,
        sets=sets or [],
        plan_sets=plan_sets or [],
        duration_s=duration_s,
        out_dir=output,
    )
    show = not (quiet or json_out)
    bar = Progress(
        TextColumn("[bold]sweep"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[tally]}"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        transient=True,
        disable=not show,
    )
    tally = {"errors": 0, "collisions": 0}
    with bar:
        task = bar.add_task("runs", total=len(campaign.runs), tally="starting workers")

        def progress(done: int, todo: int, row: dict[str, Any]) -> None:
            tally["errors"] += bool(row.get("error"))
            tally["collisions"] += bool(row.get("collisions"))
            skipped = len(campaign.runs) - todo
            bar.update(
                task,
                completed=skipped + done,
                tally=f"{tally['errors']} errors, {tally['collisions']} with collisions",
            )

        result = run_campaign(
            campaign,
            workers=workers,
            scheduler=scheduler,
            resume=resume,
            overwrite=overwrite,
            keep_logs=keep_logs,
            progress=progress,
        )
    outputs = write_outputs(campaign, result)
    doc = outputs.summary
    results = evaluate_gates(doc, gates)
    if json_out:
        emit_json(doc)
    elif not quiet:
        table = Table(title=f"auvcover sweep: {len(campaign.runs)} runs", show_header=False)
        table.add_column("figure")
        table.add_column("value", justify="right")
        for label, value in summary_rows(doc):
            table.add_row(Text(label), Text(value))
        console.print(table)
        if result.skipped:
            console.print(f"resumed: {result.skipped} finished run(s) kept, {result.ran} flown")
        for f in doc["failures"][:10]:
            console.print(Text(f"failed: {f['run_id']}: {f['why']}\n  {f['command']}"))
        if len(doc["failures"]) > 10:
            console.print(f"… {len(doc['failures']) - 10} more failures in sweep.html")
        console.print(f"table: {escape(str(result.table.parquet_path))}", highlight=False)
        console.print(f"report: {escape(str(outputs.html_path))}", highlight=False)
    for r in results:
        if not quiet or r.failed:
            mark = "[bold red]FAILED[/]" if r.failed else "[green]passed[/]"
            console.print(f"gate {mark}: ", Text(r.describe()), sep="", highlight=False)
    if any(r.failed for r in results):
        raise typer.Exit(EXIT_GATE_FAILED)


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
