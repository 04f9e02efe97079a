"""Write a :class:`~auvcover.report.core.Report` to a folder: ``report.json``, one figure
file per plot (png, svg or pdf) and the self-contained ``report.html``.

Every file is written to a temporary name and renamed, so an interrupted run leaves either
the previous file or the new one.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from ..errors import OutputError, ReportError
from ..fileio import atomic_path, atomic_write_bytes, atomic_write_text
from .core import Report
from .html import render_html

__all__ = ["FORMATS", "prepare_output_dir", "report_json", "write_report", "report_log_file"]

FORMATS = ("png", "svg", "pdf")


def prepare_output_dir(path: str | Path, flag: str = "-o") -> Path:
    """Create the output folder when its parent exists; fail early otherwise."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(
            "exists and is not a folder", where=f"{flag} {p}", hint="give a folder path"
        )
    if not p.exists():
        parent = p.parent if str(p.parent) else Path(".")
        if not parent.is_dir():
            raise OutputError(
                f"folder {parent} does not exist", where=f"{flag} {p}", hint="create it first"
            )
        try:
            p.mkdir()
        except OSError as exc:
            raise OutputError(
                f"cannot create the folder: {exc.strerror}", where=f"{flag} {p}"
            ) from None
    return p


def _clean(obj: Any) -> Any:
    """Replace non-finite floats by None so the document is strict JSON."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):
        return _clean(obj.item())
    return obj


def report_json(rep: Report) -> str:
    """The ``report.json`` text (strict JSON, no NaN)."""
    return json.dumps(_clean(rep.to_dict()), indent=2, allow_nan=False) + "\n"


def write_report(
    rep: Report,
    out_dir: str | Path,
    fmt: str = "png",
    *,
    figures: bool = True,
    gates: list[str] | tuple[str, ...] = (),
) -> dict[str, Path]:
    """Write every output of ``rep`` into ``out_dir`` (created if its parent exists).

    ``gates`` are ``--fail-if`` expressions: their results go into ``verdict`` of the
    document and the page's verdict block (:func:`~auvcover.report.gates.evaluate_gates`).

    Returns
    -------
    name → path: ``json``, ``html`` and one entry per figure.
    """
    from .gates import evaluate_gates

    results = evaluate_gates(_clean(rep.to_dict()), list(gates))
    rep.doc["verdict"] = {
        "gates": [{"expr": r.gate.expr, "value": r.value, "failed": r.failed} for r in results],
        "passed": not any(r.failed for r in results),
    }
    if fmt not in FORMATS:
        raise ReportError(
            f"unknown figure format {fmt!r}",
            where="--format",
            hint=f"use one of {', '.join(FORMATS)}",
        )
    out = prepare_output_dir(out_dir)
    paths: dict[str, Path] = {"json": atomic_write_text(out / "report.json", report_json(rep))}
    images: dict[str, tuple[str, bytes]] = {}
    captions: dict[str, str] = {}
    if figures:
        from . import plots

        dpi = rep.config.figures.dpi
        for name, fig in plots.build_figures(rep).items():
            data = plots.figure_bytes(fig, fmt, dpi)
            paths[name] = atomic_write_bytes(out / f"{name}.{fmt}", data)
            # the page embeds what a browser shows inline: PNG or SVG; a PDF gets a PNG twin
            images[name] = (
                (fmt, data)
                if fmt in ("png", "svg")
                else ("png", plots.figure_bytes(fig, "png", dpi))
            )
            captions[name] = plots.FIGURES.get(name, name)
    view = plotly_js = None
    if figures:
        from .interactive import plotly_js as _plotly_js
        from .interactive import view_3d_div

        view = view_3d_div(rep)
        plotly_js = _plotly_js() if view is not None else None
    page = render_html(_clean(rep.to_dict()), images, captions, view, plotly_js)
    with atomic_path(out / "report.html") as tmp:
        tmp.write_text(page, encoding="utf-8")
    paths["html"] = out / "report.html"
    return paths


def report_log_file(
    log_path: str | Path,
    out_dir: str | Path,
    fmt: str = "png",
    *,
    world: str | None = None,
    config: Any = None,
    gates: list[str] | tuple[str, ...] = (),
) -> tuple[Report, dict[str, Path], str]:
    """Read ``log_path``, find its true world, compute the report and write it to ``out_dir``.

    Returns the report, the written paths and where the world mesh came from. Raises
    :class:`~auvcover.errors.RecordingError` for a missing, truncated or non-auvcover log.
    """
    from ..recording import read_log
    from .core import report
    from .world import world_mesh_for_log

    if fmt not in FORMATS:
        raise ReportError(
            f"unknown figure format {fmt!r}",
            where="--format",
            hint=f"use one of {', '.join(FORMATS)}",
        )
    prepare_output_dir(out_dir)
    log = read_log(log_path)
    mesh, source = world_mesh_for_log(log, log_path, world)
    rep = report(log, world_mesh=mesh, config=config)
    if mesh is None:
        for key in ("coverage", "overhead_survey", "standoff_3d_m", "clearance_3d_m"):
            rep.doc[key] = {"reason": source}
        rep.doc["missing_figures"] = {k: source for k in rep.doc.get("missing_figures", {})}
    rep.doc["mission"]["world_mesh"] = source
    paths = write_report(rep, out_dir, fmt, gates=gates)
    return rep, paths, source
