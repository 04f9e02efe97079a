"""``sweep.html``: one self-contained page of a campaign: the summary, per parameter value a
table and the distributions of completion, collisions, near misses, the true distance error
(RMS, p95, max) and the time in recovery, and every failed run with its reproduce command."""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Sequence
from typing import Any

from ..report.html import _CSS, _fmt, _table
from .summary import group_parameters

__all__ = ["DISTRIBUTIONS", "render_sweep_html", "summary_rows"]

#: (row column, panel label) of the distribution figures
DISTRIBUTIONS: tuple[tuple[str, str], ...] = (
    ("loop_completion", "loops completed / planned"),
    ("collisions", "collisions per run"),
    ("near_misses", "near misses per run"),
    ("true_rms_m", "true distance error RMS [m]"),
    ("true_p95_m", "true distance error p95 [m]"),
    ("true_max_m", "true distance error max [m]"),
    ("recovery_s", "time in recovery [s]"),
)
_MAX_FAILURES = 500


def _d(doc: dict[str, Any], key: str, stat: str) -> Any:
    return (doc.get(key) or {}).get(stat)


def summary_rows(doc: dict[str, Any]) -> list[tuple[str, str]]:
    """(label, value) rows of a summary document, for the page and the terminal."""
    return [
        ("runs (errors)", f"{doc['runs']} ({doc['error_runs']})"),
        ("runs completing every loop", f"{_fmt(doc['completion_pct'], 1)} %"),
        ("loop completion", f"{_fmt(doc['loop_completion_pct'], 1)} %"),
        ("runs with a collision", str(doc["collision_runs"])),
        (
            "near misses (per simulated hour)",
            f"{doc['near_misses']} ({_fmt(doc['near_misses_per_hour'], 2)})",
        ),
        ("true error RMS over all samples [m]", _fmt(doc["true_rms_pooled_m"])),
        (
            "true error p95 median / max over runs [m]",
            f"{_fmt(_d(doc, 'true_p95_m', 'median'))} / {_fmt(_d(doc, 'true_p95_m', 'max'))}",
        ),
        (
            "true error max median / max over runs [m]",
            f"{_fmt(_d(doc, 'true_max_m', 'median'))} / {_fmt(_d(doc, 'true_max_m', 'max'))}",
        ),
        ("3D minimum clearance, worst run [m]", _fmt(_d(doc, "min_clearance_m", "min"))),
        ("time in recovery, mean per run [s]", _fmt(_d(doc, "recovery_s", "mean"), 1)),
        ("simulated time [h]", _fmt(doc["sim_time_h"], 2)),
    ]


def _group_table(group: dict[str, Any]) -> str:
    header = [
        group["key"],
        "runs",
        "errors",
        "completion %",
        "collision runs",
        "near misses /h",
        "RMS pooled [m]",
        "p95 median [m]",
        "max worst [m]",
        "min clearance [m]",
        "recovery mean [s]",
    ]
    rows = [
        [
            str(v["value"]),
            str(v["runs"]),
            str(v["error_runs"]),
            _fmt(v["completion_pct"], 1),
            str(v["collision_runs"]),
            _fmt(v["near_misses_per_hour"], 2),
            _fmt(v["true_rms_pooled_m"]),
            _fmt(_d(v, "true_p95_m", "median")),
            _fmt(_d(v, "true_max_m", "max")),
            _fmt(_d(v, "min_clearance_m", "min")),
            _fmt(_d(v, "recovery_s", "mean"), 1),
        ]
        for v in group["values"]
    ]
    return _table(header, rows)


def _per_run(rows: Sequence[dict[str, Any]], key: str) -> list[float]:
    from .summary import run_value

    return [v for r in rows if not r.get("error") and (v := run_value(r, key)) is not None]


def render_sweep_html(
    doc: dict[str, Any], rows: Sequence[dict[str, Any]], title: str = "auvcover sweep"
) -> str:
    """The page of a campaign: ``doc`` from :func:`~auvcover.sweep.summary.summarize` over
    ``rows`` (the table's rows in order)."""
    from ..report.sweep_plots import distribution_png

    t = html.escape(title)
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{t}</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>{t}</h1>",
        "<h2>Summary</h2>",
        _table(["figure", "value"], [[a, b] for a, b in summary_rows(doc)]),
    ]
    keys = group_parameters(rows, doc.get("parameters", []))
    splits: list[tuple[str, dict[str, list[dict[str, Any]]]]] = []
    for key in keys:
        by: dict[str, list[dict[str, Any]]] = {}
        for r in rows:
            by.setdefault(str(r.get(key)), []).append(r)
        splits.append((key, by))
    if not splits:
        splits.append(("all runs", {"all": list(rows)}))
    groups = {g["key"]: g for g in doc.get("by_parameter", [])}
    for key, by in splits:
        parts.append(f"<h2>By {html.escape(key)}</h2>")
        if key in groups:
            parts.append(_group_table(groups[key]))
        data = {v: {m: _per_run(rs, m) for m, _ in DISTRIBUTIONS} for v, rs in by.items()}
        png = distribution_png(key, data, DISTRIBUTIONS)
        uri = f"data:image/png;base64,{base64.b64encode(png).decode('ascii')}"
        parts.append(
            f'<figure><img alt="distributions by {html.escape(key)}" src="{uri}">'
            f"<figcaption>Per-run distributions by {html.escape(key)} (finished runs; box: "
            "quartiles, whiskers 1.5 IQR, points: runs).</figcaption></figure>"
        )
    fails = doc.get("failures", [])
    parts.append(f"<h2>Failures ({len(fails)})</h2>")
    if fails:
        shown = fails[:_MAX_FAILURES]
        parts.append(
            _table(
                ["run", "why", "reproduce"], [[f["run_id"], f["why"], f["command"]] for f in shown]
            )
        )
        if len(fails) > len(shown):
            parts.append(
                f'<p class="note">{len(fails) - len(shown)} more in summary.json and runs.csv</p>'
            )
    else:
        parts.append("<p>none: no run had an error, an abort or a collision.</p>")
    parts += [
        "<h2>summary.json</h2>",
        "<details><summary>every figure</summary><pre>",
        html.escape(json.dumps(doc, indent=2)),
        "</pre></details>",
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"
