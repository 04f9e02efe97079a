"""The campaign summary: ``summary.json``, ``sweep --json`` and what ``--fail-if`` gates read
(:mod:`auvcover.report.gates`, e.g. ``collision_runs>0``, ``true_max_m.max>3``,
``by_parameter.0.values.1.completion_pct<90``).

Counts are over the runs of the table (``runs``, ``error_runs``, ``completed_runs``,
``collision_runs``, ``near_miss_runs``, ``collisions``, ``near_misses``); percentages
are ``completion_pct`` (runs that flew every loop without abort) and
``loop_completion_pct`` (loops completed / planned); ``near_misses_per_hour`` is per
simulated hour. Per-run figures (:data:`RUN_METRICS`) get their distribution over the runs
that finished: ``n``, ``min``, ``median``, ``mean``, ``p95``, ``max`` (None without runs;
``near_misses_per_run``, ``collisions_per_run`` for the counts);
``true_rms_pooled_m`` is the RMS over every following sample of every run. ``by_parameter``
repeats all of it per value of each grid key with more than one value (and of
``world_group`` when the campaign has several). ``failures`` lists the runs with an error,
an abort (other than the ``--duration-s`` limit) or a collision, with the command that reproduces each.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["RUN_METRICS", "summarize", "group_parameters", "failures", "run_value"]

#: per-run figures whose distribution over runs the summary gives
RUN_METRICS = (
    "true_rms_m",
    "true_p95_m",
    "true_max_m",
    "min_clearance_m",
    "near_misses",
    "collisions",
    "recovery_s",
    "loop_completion",
)


def _num(v: Any) -> float | None:
    if v is None or isinstance(v, bool):
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _ok(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    return [r for r in rows if not r.get("error")]


def run_value(r: dict[str, Any], key: str) -> float | None:
    """A row's figure ``key`` as a finite float (``loop_completion``: loops completed /
    planned), or None."""
    if key == "loop_completion":
        planned = _num(r.get("planned_loops"))
        done = _num(r.get("completed_loops"))
        if planned is None or done is None:
            return None
        return done / planned if planned > 0 else 1.0
    return _num(r.get(key))


def _dist(values: list[float]) -> dict[str, Any]:
    if not values:
        return {"n": 0, "min": None, "median": None, "mean": None, "p95": None, "max": None}
    a = np.asarray(values, dtype=float)
    return {
        "n": int(a.size),
        "min": float(a.min()),
        "median": float(np.median(a)),
        "mean": float(a.mean()),
        "p95": float(np.percentile(a, 95.0)),
        "max": float(a.max()),
    }


def _stats(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    ok = _ok(rows)
    sim_s = sum(_num(r.get("sim_time_s")) or 0.0 for r in ok)
    near = int(sum(_num(r.get("near_misses")) or 0 for r in ok))
    planned = sum(_num(r.get("planned_loops")) or 0 for r in ok)
    done = sum(_num(r.get("completed_loops")) or 0 for r in ok)
    n_samples = sum(_num(r.get("follow_samples")) or 0 for r in ok if _num(r.get("true_rms_m")))
    sq = sum(
        (_num(r.get("follow_samples")) or 0) * (_num(r.get("true_rms_m")) or 0) ** 2 for r in ok
    )
    out: dict[str, Any] = {
        "runs": len(rows),
        "error_runs": len(rows) - len(ok),
        "completed_runs": sum(1 for r in ok if r.get("completed")),
        "completion_pct": 100.0 * sum(1 for r in ok if r.get("completed")) / len(ok)
        if ok
        else None,
        "loop_completion_pct": 100.0 * done / planned if planned else None,
        "collision_runs": sum(1 for r in ok if (_num(r.get("collisions")) or 0) > 0),
        "collisions": int(sum(_num(r.get("collisions")) or 0 for r in ok)),
        "near_miss_runs": sum(1 for r in ok if (_num(r.get("near_misses")) or 0) > 0),
        "near_misses": near,
        "sim_time_h": sim_s / 3600.0,
        "near_misses_per_hour": near / (sim_s / 3600.0) if sim_s > 0 else None,
        "true_rms_pooled_m": math.sqrt(sq / n_samples) if n_samples else None,
    }
    for key in RUN_METRICS:
        name = f"{key}_per_run" if key in ("near_misses", "collisions") else key
        out[name] = _dist([v for r in ok if (v := run_value(r, key)) is not None])
    return out


def group_parameters(rows: Sequence[dict[str, Any]], param_keys: Sequence[str]) -> list[str]:
    """The columns the distributions are split by: grid keys with more than one value, and
    ``world_group`` when there are several."""
    keys = [k for k in param_keys if len({r.get(k) for r in rows}) > 1]
    if len({r.get("world_group") for r in rows}) > 1:
        keys.append("world_group")
    return keys


def _values_in_order(rows: Sequence[dict[str, Any]], key: str) -> list[Any]:
    return list(dict.fromkeys(r.get(key) for r in rows))


def failures(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Runs with an error, an abort (other than ``--duration-s``) or a collision: run_id,
    why, command (the plan command when planning failed)."""
    out = []
    for r in rows:
        why = ""
        if r.get("error"):
            why = f"error: {r['error']}"
        else:
            parts = []
            if r.get("aborted") and r.get("reason") != "duration_limit":
                parts.append(f"aborted: {r.get('reason')}")
            if (_num(r.get("collisions")) or 0) > 0:
                parts.append(f"{int(r['collisions'])} collision(s)")
            why = "; ".join(parts)
        if why:
            cmd = r.get("command", "")
            if (r.get("error") or "").startswith("plan:") and r.get("plan_command"):
                cmd = r["plan_command"]
            out.append({"run_id": r["run_id"], "why": why, "command": cmd})
    return out


def summarize(rows: Sequence[dict[str, Any]], param_keys: Sequence[str]) -> dict[str, Any]:
    """The summary document of a campaign's rows (see the module docstring)."""
    doc: dict[str, Any] = {"schema": "auvcover/sweep/1", **_stats(rows)}
    groups = []
    for key in group_parameters(rows, param_keys):
        values = []
        for v in _values_in_order(rows, key):
            sub = [r for r in rows if r.get(key) == v]
            values.append({"value": v, **_stats(sub)})
        groups.append({"key": key, "values": values})
    doc["parameters"] = list(param_keys)
    doc["by_parameter"] = groups
    doc["failures"] = failures(rows)
    return doc
