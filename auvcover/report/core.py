"""``report(log) -> Report``: every figure of a recorded mission (paper §7), as one pure call.

The CLI reads the log, loads the true world mesh, calls :func:`report`, then writes
``report.json`` (:meth:`Report.to_dict`), the figures and ``report.html``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import trimesh

from .. import __version__
from ..recording.types import MissionLog
from . import coverage as cov
from . import metrics
from .config import CameraConfig, ReportConfig

__all__ = ["Report", "report", "planned_band", "surveyed_area"]


@dataclass(frozen=True, eq=False)
class Report:
    """Figures of one mission.

    doc : the JSON document (``report.json``): every figure, plain data.
    log : the log reported on (for the figures).
    coverage : per-face coverage by profile following, or None (no world mesh or no plan).
    overhead : the same for the overhead lawnmower survey, or None.
    world_mesh : the true world used for coverage and figures, or None.
    config : settings used.
    """

    doc: dict[str, Any]
    log: MissionLog
    coverage: cov.CoverageResult | None = None
    overhead: cov.CoverageResult | None = None
    world_mesh: trimesh.Trimesh | None = None
    config: ReportConfig = field(default_factory=ReportConfig)

    def to_dict(self) -> dict[str, Any]:
        """The ``report.json`` document."""
        return self.doc


def _offset(log: MissionLog) -> float:
    """Ω of the plan, else the median δ in force, else the recorded δ [m]."""
    if log.plan is not None:
        return float(log.plan.params.offset_m)
    off = np.asarray(log.offset_m, dtype=float)
    off = off[np.isfinite(off)]
    if off.size:
        return float(np.median(off))
    return float(log.meta.get("offset_m", 5.0))


def planned_band(log: MissionLog, aperture_rad: float) -> tuple[float, float] | None:
    """Target depth band ``(top, bottom)`` [m]: the planned levels ± half the footprint."""
    if log.plan is None or not log.plan.loops:
        return None
    depths = [lp.depth_m for lp in log.plan.loops]
    half = float(log.plan.params.offset_m * np.tan(0.5 * aperture_rad))
    return min(depths) - half, max(depths) + half


def surveyed_area(log: MissionLog, margin_m: float) -> np.ndarray | None:
    """(2, 2) north/east box of the planned paths grown by ``margin_m`` [m]."""
    if log.plan is None or not log.plan.loops:
        return None
    pts = np.vstack([lp.path for lp in log.plan.loops])
    return np.array([pts.min(axis=0) - margin_m, pts.max(axis=0) + margin_m])


def _coverage(log: MissionLog, mesh: trimesh.Trimesh, cfg: ReportConfig):
    plan = log.plan
    omega = _offset(log)
    camera = cov.Camera.from_config(
        cfg.camera,
        plan_aperture_rad=None if plan is None else plan.params.aperture_rad,
        offset_m=omega,
    )
    plan_aperture = plan.params.aperture_rad if plan is not None else camera.aperture_rad
    band = planned_band(log, plan_aperture)
    area = surveyed_area(log, cfg.coverage.area_margin_m)
    if band is None or area is None:
        return None, None, {"reason": "the log has no plan: no target band or area"}
    faces = cov.target_faces(mesh, band, area, np.radians(cfg.coverage.min_slope_deg))
    idx = cov.sample_poses(
        log.true_pose, cfg.coverage.pose_spacing_m, omega, cfg.coverage.max_depth_m
    )
    pos, axes = cov.following_cameras(np.asarray(log.true_pose)[idx], camera.mount_x_m)
    follow = cov.camera_coverage(mesh, faces, pos, axes, camera, cfg.coverage)
    follow.summary.update(
        band_m=[float(band[0]), float(band[1])],
        area_ne_m=area.tolist(),
        offset_m=omega,
        min_slope_deg=cfg.coverage.min_slope_deg,
    )
    altitude = (
        cfg.coverage.overhead_altitude_m if cfg.coverage.overhead_altitude_m is not None else omega
    )
    summit = cov.summit_depth(mesh, area)
    depth = max(summit - altitude, cfg.coverage.overhead_min_depth_m)
    overlap = plan.params.overlap
    # footprint width on the summit, where the survey is closest to the structure; a
    # structure that rises above the survey (an island) is seen first at the band's top
    above = summit - depth if summit > depth else float(band[0]) - depth
    spacing = 2.0 * above * np.tan(0.5 * camera.aperture_rad) * (1.0 - overlap)
    spacing = max(spacing, cfg.coverage.pose_spacing_m)
    note = None
    if depth > summit - altitude + 1e-9:
        top = f"{summit:.1f} m depth" if summit >= 0.0 else f"{-summit:.1f} m above the surface"
        note = (
            f"the structure rises to {top}: the overhead survey flies at its "
            f"minimum depth {depth:.1f} m (coverage.overhead_min_depth_m) instead of "
            f"{altitude:g} m above the summit"
        )
        gap = float(band[0]) - depth
        if gap > camera.range_m:
            note += (
                f", {gap:.1f} m above the target band, beyond the camera's "
                f"{camera.range_m:g} m range"
            )
    opos, oaxes, info = cov.lawnmower_cameras(area, depth, spacing, cfg.coverage.pose_spacing_m)
    over = cov.camera_coverage(mesh, faces, opos, oaxes, camera, cfg.coverage)
    over.summary.update(
        depth_m=float(depth),
        altitude_above_summit_m=float(summit - depth),
        summit_depth_m=float(summit),
        line_spacing_m=float(spacing),
        **info,
    )
    if note is not None:
        over.summary["note"] = note
    return follow, over, None


def _aborted(log: MissionLog) -> bool:
    """The run's own verdict (``end`` event) when recorded, else whether it logged an abort."""
    for ev in reversed(log.events):
        if ev.kind == "end" and "aborted" in ev.detail:
            return bool(ev.detail["aborted"])
    return any(e.kind == "abort" for e in log.events)


def _events_doc(log: MissionLog) -> dict[str, Any]:
    counts = metrics.event_counts(log)
    return {
        "turn90_count": counts.get("turn90", 0),
        "recovery_count": counts.get("recovery_start", 0),
        "near_miss_count": counts.get("near_miss", 0),
        "collision_count": counts.get("collision", 0),
        "counts": counts,
    }


def report(
    log: MissionLog,
    *,
    world_mesh: trimesh.Trimesh | None = None,
    camera: CameraConfig | None = None,
    config: ReportConfig | None = None,
) -> Report:
    """Compute every figure of ``log``.

    Parameters
    ----------
    log : the recorded mission.
    world_mesh : the TRUE world (NED), for coverage; None skips coverage.
    camera : the payload camera; overrides ``config.camera``.
    config : camera, coverage and figure settings (defaults: :class:`ReportConfig`).

    Returns
    -------
    :class:`Report`; ``report.doc`` is the ``report.json`` document. Its top-level keys:
    ``mission``, ``distance_error_m``, ``true_distance_error_m``, ``slope_deg`` (each
    ``n, mean, rms, std, p95, max``; p95 and max of |x|), ``coverage_fraction``,
    ``coverage``, ``overhead_survey``, ``per_loop``, ``per_behaviour``,
    ``time_per_behaviour_s``, ``time_per_state_s``, ``events``, ``turn90_count``,
    ``recovery_count``, ``profile_lost_s``, ``loops``, ``transits``, ``clearance_m``.
    """
    cfg = config or ReportConfig()
    if camera is not None:
        cfg = replace(cfg, camera=camera)
    t = np.asarray(log.t, dtype=float)
    dt = metrics.sample_durations(t)
    loops = metrics.loop_metrics(log)
    ev = _events_doc(log)
    clearance = np.asarray(log.clearance_m, dtype=float)
    clearance = clearance[np.isfinite(clearance)]
    doc: dict[str, Any] = {
        "schema": "auvcover/report/1",
        "auvcover_version": __version__,
        "mission": {
            "name": log.meta.get("name", log.meta.get("mission")),
            "type": log.meta.get("type"),
            "seed": log.meta.get("seed"),
            "world": log.meta.get("world_source", log.meta.get("world")),
            "duration_s": float(t[-1] - t[0] + dt[-1]) if t.size else 0.0,
            "samples": int(t.size),
            "planned_loops": len(log.plan.loops) if log.plan is not None else len(loops),
            "completed_loops": int(sum(1 for lp in loops if lp.get("completed"))),
            "aborted": _aborted(log),
        },
    }
    doc.update(metrics.error_metrics(log))
    doc["coverage_fraction"] = None
    doc["time_per_behaviour_s"] = metrics.time_per_label(log.behaviour, dt)
    doc["time_per_state_s"] = metrics.time_per_label(log.state, dt)
    doc["turn90_count"] = ev["turn90_count"]
    doc["recovery_count"] = ev["recovery_count"]
    doc["profile_lost_s"] = metrics.profile_lost_time(log, dt)
    doc["events"] = ev
    doc["clearance_m"] = {
        "min": float(clearance.min()) if clearance.size else None,
        "mean": float(clearance.mean()) if clearance.size else None,
    }
    doc["loops"] = {
        "durations_s": [lp["duration_s"] for lp in loops],
        "total_s": float(sum(lp["duration_s"] for lp in loops)),
    }
    transits = metrics.segment_durations(log, "transit")
    doc["transits"] = {
        "durations_s": [s["duration_s"] for s in transits],
        "total_s": float(sum(s["duration_s"] for s in transits)),
        "segments": transits,
    }
    doc["per_loop"] = loops
    doc["per_behaviour"] = metrics.behaviour_metrics(log)
    follow = over = None
    if world_mesh is None:
        doc["coverage"] = {"reason": "no world mesh"}
        doc["overhead_survey"] = {"reason": "no world mesh"}
    else:
        follow, over, why = _coverage(log, world_mesh, cfg)
        if follow is None:
            doc["coverage"] = dict(why)
            doc["overhead_survey"] = dict(why)
        else:
            doc["coverage"] = follow.summary
            doc["overhead_survey"] = over.summary
            doc["coverage_fraction"] = follow.summary["fraction"]
    return Report(
        doc=doc, log=log, coverage=follow, overhead=over, world_mesh=world_mesh, config=cfg
    )
