"""One self-contained ``report.html``: tables of the headline figures and every plot
embedded as a base64 ``data:`` URI (no external file, script or network access)."""

from __future__ import annotations

import base64
import html
import json
from typing import Any

__all__ = ["render_html", "headline_rows"]

_MIME = {"png": "image/png", "svg": "image/svg+xml"}

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2em auto;max-width:1200px;color:#222;padding:0 1em}
h1{font-size:1.5em}h2{font-size:1.2em;border-bottom:1px solid #ddd;padding-bottom:.2em;margin-top:1.6em}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.25em .6em;text-align:right}
th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}
p.note{color:#8a5a00;font-size:.9em}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #eee}figcaption{font-size:.9em;color:#555}
pre{background:#f7f7f7;padding:1em;overflow:auto;font-size:.8em}
"""


def _fmt(v: Any, nd: int = 3) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    return str(v)


def _pct(v: Any) -> str:
    return "–" if v is None else f"{100.0 * v:.1f} %"


def headline_rows(doc: dict[str, Any]) -> list[tuple[str, str]]:
    """(label, value) rows of the headline figures, shared by the HTML and the terminal table."""
    m = doc.get("mission", {})
    rows = [
        ("mission", _fmt(m.get("name"))),
        ("duration [s]", _fmt(m.get("duration_s"), 1)),
        ("loops completed / planned", f"{m.get('completed_loops')} / {m.get('planned_loops')}"),
    ]
    for key, label in (
        ("true_distance_error_m", "true distance error [m]"),
        ("distance_error_m", "estimated distance error δ − d̂ [m]"),
        ("slope_deg", "slope [deg]"),
    ):
        s = doc.get(key, {})
        rows.append(
            (
                f"{label}: RMS / p95 / max",
                f"{_fmt(s.get('rms'))} / {_fmt(s.get('p95'))} / {_fmt(s.get('max'))}",
            )
        )
    cov = doc.get("coverage", {})
    over = doc.get("overhead_survey", {})
    rows.append(
        (
            "coverage: profile following / overhead survey",
            f"{_pct(cov.get('fraction'))} / {_pct(over.get('fraction'))}",
        )
    )
    rows.append(
        (
            "good incidence: profile following / overhead",
            f"{_pct(cov.get('fraction_good_incidence'))} / {_pct(over.get('fraction_good_incidence'))}",
        )
    )
    rows.append(
        ("90° turns / recoveries", f"{doc.get('turn90_count')} / {doc.get('recovery_count')}")
    )
    rows.append(("time with profile lost [s]", _fmt(doc.get("profile_lost_s"), 1)))
    ev = doc.get("events", {})
    rows.append(
        ("near misses / collisions", f"{ev.get('near_miss_count')} / {ev.get('collision_count')}")
    )
    rows.append(("min clearance [m]", _fmt(doc.get("clearance_m", {}).get("min"))))
    return rows


def report_notes(doc: dict[str, Any]) -> list[str]:
    """Why a headline figure is missing or not what it seems, for the HTML and the terminal."""
    notes = []
    cov = doc.get("coverage", {})
    if "reason" in cov:
        notes.append(f"coverage not computed: {cov['reason']}")
    over = doc.get("overhead_survey", {})
    if "note" in over:
        notes.append(f"overhead survey: {over['note']}")
    return notes


def _table(header: list[str], rows: list[list[str]]) -> str:
    th = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows
    )
    return f"<table><thead><tr>{th}</tr></thead><tbody>{body}</tbody></table>"


def render_html(
    doc: dict[str, Any], images: dict[str, tuple[str, bytes]], captions: dict[str, str]
) -> str:
    """The report page.

    Parameters
    ----------
    doc : the ``report.json`` document.
    images : figure name → (format ``png`` or ``svg``, encoded bytes).
    captions : figure name → caption.
    """
    name = html.escape(str(doc.get("mission", {}).get("name") or "mission"))
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>auvcover report: {name}</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>auvcover report: {name}</h1>",
        "<h2>Summary</h2>",
        _table(["figure", "value"], [[a, b] for a, b in headline_rows(doc)]),
    ]
    parts += [f'<p class="note">{html.escape(n)}</p>' for n in report_notes(doc)]
    loops = doc.get("per_loop", [])
    if loops:
        rows = []
        for lp in loops:
            te = lp.get("true_distance_error_m", {})
            rows.append(
                [
                    str(lp["index"]),
                    _fmt(lp.get("depth_m"), 1),
                    _fmt(lp.get("completed")),
                    _fmt(lp.get("duration_s"), 1),
                    _fmt(lp.get("length_m"), 1),
                    _fmt(te.get("rms")),
                    _fmt(te.get("max")),
                    str(lp.get("turn90_count", 0)),
                    str(lp.get("recovery_count", 0)),
                ]
            )
        parts += [
            "<h2>Loops</h2>",
            _table(
                [
                    "loop",
                    "depth [m]",
                    "completed",
                    "duration [s]",
                    "length [m]",
                    "true err RMS [m]",
                    "true err max [m]",
                    "90° turns",
                    "recoveries",
                ],
                rows,
            ),
        ]
    beh = doc.get("per_behaviour", {})
    if beh:
        rows = [
            [
                b,
                _fmt(v.get("time_s"), 1),
                _fmt(v.get("true_distance_error_m", {}).get("rms")),
                _fmt(v.get("distance_error_m", {}).get("rms")),
            ]
            for b, v in beh.items()
        ]
        parts += [
            "<h2>Behaviours</h2>",
            _table(["behaviour", "time [s]", "true err RMS [m]", "est. err RMS [m]"], rows),
        ]
    parts.append("<h2>Figures</h2>")
    for key, (fmt, data) in images.items():
        uri = f"data:{_MIME[fmt]};base64,{base64.b64encode(data).decode('ascii')}"
        cap = html.escape(captions.get(key, key))
        parts.append(
            f'<figure id="{html.escape(key)}"><img alt="{html.escape(key)}" src="{uri}"><figcaption>{cap}</figcaption></figure>'
        )
    parts += [
        "<h2>report.json</h2>",
        "<details><summary>every figure</summary><pre>",
        html.escape(json.dumps(doc, indent=2)),
        "</pre></details>",
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"
