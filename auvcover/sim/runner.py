"""The one simulation loop (paper §6.1 architecture, §7 experiments): it ties the true
world, the vehicle, navigation, sonar, mapping, profile estimation, the task executor and
the followers together, and records everything.

Each step of ``dt`` (``executor.dt_s``), in this order:

1. the executor turns the latest navigation estimate and profile estimates into a velocity
   setpoint (behaviours → low-level merge with limits); the safety back-off overrides it;
2. the vehicle dynamics (+ water current) advance the truth;
3. navigation updates the estimate from the truth (sensor models);
4. the sonar fires the beams of the step against the true world, each stamped with the true
   and estimated pose at its own time;
5. the beams go into the local map with the estimated per-beam poses.
   Steps 4-5 are deferred until something reads the map (the next profile estimate, map
   cloud or map reset, at most ``_SONAR_BATCH_STEPS`` steps): the beams of the steps since
   are then fired in one Embree call. They, their poses and random draws are exactly
   those of firing step by step, and the map holds the same beams whenever it is read;
   only the per-call overhead is shared (the sonar log then has one ``LaserScan`` per
   batch and sweep direction);
6. every ``estimation.update_period_s`` the regions' profiles are re-estimated;
7. safety: the true hull clearance is checked (see below);
8. the recorder writes telemetry at ``executor.log_rate_hz``, beams, estimates at the update
   rate, occupied cells every ``executor.map_cloud_period_s`` and events.

Safety: when the true clearance falls below ``vehicle.safety_margin_m`` a ``near_miss``
event is logged (and a ``collision`` too if the clearance is ≤ 0, i.e. the hull touches the
world); each contact episode counts once, until the clearance is back above the margin. The
vehicle then backs off for ``executor.back_off_s`` at transit speed along the clearance
gradient (estimated by finite differences of the true clearance), which overrides the
executor. The clearance is not sampled at a fixed rate but exactly as often as needed: the
next check is scheduled for when the clearance could first have dropped to the margin, given
the vehicle's present speed, its acceleration limits and the current's gusts, so far from
the structure it costs almost nothing. The telemetry's ``clearance_m`` is the latest check.

Determinism: one ``numpy.random.Generator`` per component (world/prior, vehicle/current,
navigation, sonar), spawned from the seed with ``SeedSequence``; no wall clock enters the
simulation or the log, so the same mission and seed give a byte-identical log.
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ..control.safety import SafetyFilter
from ..errors import SimulationError
from ..estimation import ProfileEstimator
from ..mapping import LocalMap
from ..mission.executor import Executor, make_executor
from ..mission.schema import Mission, mission_to_mapping
from ..online.evidence import EvidenceGatherer
from ..planning.io import plan_to_mapping
from ..recording.writer import Recorder
from .altimeter import Altimeter
from .navigation import Navigation
from .sonar import Sonar
from .vehicle import Vehicle, VehicleState
from .world import World, load_world

__all__ = ["MissionResult", "run", "Progress", "component_rngs"]

log = logging.getLogger(__name__)

#: progress callback: (sim time [s], expected duration [s], completed loops, planned loops, state)
Progress = Callable[[float, float, int, int, str], None]

#: appending keeps the earlier components' streams (SeedSequence children are indexed)
_COMPONENTS = ("world", "vehicle", "navigation", "sonar", "altimeter")
#: the sonar fires the beams of several steps at once when nothing needs them earlier
_SONAR_BATCH_STEPS = 8


def component_rngs(seed: int) -> dict[str, np.random.Generator]:
    """One generator per component, spawned from ``seed`` (order fixed by ``_COMPONENTS``)."""
    children = np.random.SeedSequence(seed).spawn(len(_COMPONENTS))
    return {name: np.random.default_rng(ss) for name, ss in zip(_COMPONENTS, children, strict=True)}


@dataclass(frozen=True)
class MissionResult:
    """What a run achieved (also the ``--json`` output of ``auvcover run``).

    Errors are over the telemetry samples taken while following (executor state ``follow``):
    ``true`` = δ − true distance in the following plane, ``est`` = δ − d̂.
    """

    name: str
    type: str
    seed: int
    completed_loops: int
    planned_loops: int
    collisions: int
    near_misses: int
    sim_time_s: float
    wall_time_s: float
    real_time_factor: float
    aborted: bool
    reason: str
    rms_true_error_m: float
    max_true_error_m: float
    rms_est_error_m: float
    max_est_error_m: float
    follow_samples: int
    turn90: int
    recoveries: int
    ceiling_turns: int
    min_clearance_m: float
    log: str | None = None
    log_bytes: int = 0
    log_messages: int = 0
    event_counts: dict[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (NaN → None)."""
        out = asdict(self)
        for k, v in out.items():
            if isinstance(v, float) and not math.isfinite(v):
                out[k] = None
            elif isinstance(v, float):
                out[k] = round(v, 4)
        return out


def _initial_pose(mission: Mission) -> np.ndarray:
    if mission.type == "transect":
        tr = mission.transect
        return np.array([tr.start_ne_m[0], tr.start_ne_m[1], 0.0, math.radians(tr.heading_deg)])
    plan = mission.plan
    loop = plan.loops[0]
    if plan.transits and len(plan.transits[0].waypoints):
        p = plan.transits[0].waypoints[0]
        return np.array([p[0], p[1], p[2], loop.start_heading_rad])
    return np.array([loop.start[0], loop.start[1], 0.0, loop.start_heading_rad])


def _plan_polylines(mission: Mission) -> list[tuple[str, np.ndarray]]:
    if mission.plan is None:
        tr = mission.transect
        psi = math.radians(tr.heading_deg)
        a = np.array([tr.start_ne_m[0], tr.start_ne_m[1], tr.start_depth_m])
        b = a + tr.length_m * np.array([math.cos(psi), math.sin(psi), 0.0])
        return [("transect", np.stack([a, b]))]
    out = []
    for i, loop in enumerate(mission.plan.loops):
        pts = np.column_stack([loop.path, np.full(len(loop.path), loop.depth_m)])
        out.append((f"loop{i}", pts))
    for i, tr in enumerate(mission.plan.transits):
        out.append((f"transit{i}", np.asarray(tr.waypoints, dtype=float)))
    return out


class _Safety:
    """True-clearance watch (scoring only) with adaptive scheduling.

    Nothing here acts on the vehicle: it measures the true hull clearance to log near-miss
    and collision events and the minimum clearance. The vehicle's own safety is the safety
    filter (:mod:`auvcover.control.safety`), which sees only what the vehicle senses.
    """

    def __init__(self, mission: Mission, world: World):
        v = mission.vehicle
        self.world = world
        self.size = (v.length_m, v.width_m, v.height_m)
        self.margin = v.safety_margin_m
        #: hull half-diagonal [m]: a hull point moves at most |v| + |r|·R
        self.reach = 0.5 * math.sqrt(v.length_m**2 + v.width_m**2 + v.height_m**2)
        # worst-case growth of the speed of any hull point [m/s²]
        self.accel = math.sqrt(3.0) * v.max_accel_mps2 + self.reach * math.radians(
            v.max_yaw_accel_degps2
        )
        cur = mission.current
        #: worst-case change of the current's speed over a check interval is bounded by its
        #: gust amplitude (both components)
        self.gust = 2.0 * math.sqrt(2.0) * cur.gust_mps
        self.next_check = 0.0
        self.clearance = math.inf
        self.min_clearance = math.inf
        self.in_contact = False
        #: the current contact episode has already been counted as a collision
        self.episode_collided = False
        self.near_misses = 0
        self.collisions = 0

    def check(
        self,
        t: float,
        eta: np.ndarray,
        ground_speed: float,
        yaw_rate: float,
        events: list[tuple[str, dict[str, Any]]],
    ) -> float:
        """Measure the clearance, log contact events, schedule the next check.

        The next check comes when the clearance could first have reached the margin: the
        hull moves at most ``s(τ) = (|v| + |r|·R + gust)·τ + ½·a_max·τ²`` in τ, so the check
        is due when ``s(τ)`` equals the slack above the margin. A contact episode (inside
        the margin) counts one near miss, and one collision if the hull touched (≤ 0) at any
        time during it; it ends when the clearance is back above the margin.
        """
        c = self.world.clearance(eta, self.size)
        self.clearance = c
        if c < self.min_clearance:
            self.min_clearance = c
        slack = c - self.margin
        if slack <= 0.0:
            self.next_check = t
        else:
            v0 = ground_speed + abs(yaw_rate) * self.reach + self.gust
            tau = (-v0 + math.sqrt(v0 * v0 + 2.0 * self.accel * slack)) / self.accel
            self.next_check = t + tau
        if slack < 0.0:
            if not self.in_contact:
                self.in_contact = True
                self.episode_collided = False
                self.near_misses += 1
                events.append(("near_miss", {"clearance_m": round(c, 3)}))
            if c <= 0.0 and not self.episode_collided:
                self.collisions += 1
                self.episode_collided = True
                events.append(("collision", {"clearance_m": round(c, 3)}))
        else:
            self.in_contact = False
        return c


def run(
    mission: Mission,
    recorder: Recorder | None = None,
    *,
    seed: int | None = None,
    duration_s: float | None = None,
    progress: Progress | None = None,
    world: World | None = None,
    map_path: str | os.PathLike[str] | None = None,
) -> MissionResult:
    """Fly ``mission`` in the simulator.

    Parameters
    ----------
    mission : validated mission.
    recorder : open log recorder, or None for no log. The run owns it: it is closed (and
        renamed into place) when the run ends, also on Ctrl-C; after any other exception the
        finished file is left as ``<log>.part``.
    seed : overrides ``mission.seed``.
    duration_s : stop after this much simulated time (the mission then counts as aborted
        unless it finished earlier).
    progress : called about once per simulated 10 s.
    world : a prebuilt true world for this mission (saves loading it again across seeds);
        it must come from ``mission.world``.
    map_path : where to write the local OctoMap as ``.bt`` when the run ends (octovis, ROS
        ``octomap_server``). The map is local and reset between loops, so this is the map
        of the last loop or transect.

    Returns
    -------
    MissionResult
    """
    seed = mission.seed if seed is None else int(seed)
    rngs = component_rngs(seed)
    wall0 = time.perf_counter()
    try:
        result = _run(mission, recorder, seed, rngs, duration_s, progress, world, wall0, map_path)
    except KeyboardInterrupt:
        if recorder is not None and not recorder.closed:
            recorder.close()
        raise
    except BaseException:
        if recorder is not None and not recorder.closed:
            recorder.close(keep_part=True)
        raise
    return result


def _run(
    mission: Mission,
    recorder: Recorder | None,
    seed: int,
    rngs: dict[str, np.random.Generator],
    duration_s: float | None,
    progress: Progress | None,
    world: World | None,
    wall0: float,
    map_path: str | os.PathLike[str] | None = None,
) -> MissionResult:
    if mission.type == "coverage" and (mission.plan is None or not mission.plan.loops):
        raise SimulationError("a coverage mission needs a plan with loops", where="plan")
    if world is None:
        world = load_world(mission.world, mission.base_dir, rngs["world"])
    ex: Executor = make_executor(mission)
    plane = ex.plane
    dt = mission.executor.dt_s
    eta0 = _initial_pose(mission)
    vehicle = Vehicle(
        mission.vehicle, mission.current, rngs["vehicle"], VehicleState(eta0, np.zeros(4))
    )
    nav = Navigation(mission.navigation, rngs["navigation"], eta0)
    sonar = Sonar(mission.sonar, world, rngs["sonar"])
    sonar.set_plane(plane)
    local_map = LocalMap(mission.mapping, max_range_m=mission.sonar.max_range_m)
    offset = mission.offset_m
    estimator = ProfileEstimator(plane, offset, mission.vehicle, mission.estimation)
    safety = _Safety(mission, world)
    # the vehicle's own safety: evidence from its sensors, its map and the prior it planned on
    v = mission.vehicle
    hull = (v.length_m, v.width_m, v.height_m)
    guard = SafetyFilter(
        mission.safety,
        v,
        follow_sway_mps=mission.control.horizontal.sway_speed_mps,
        dt=dt,
    )
    gatherer = EvidenceGatherer(
        mission.safety,
        hull,
        sonar_half_beam_rad=0.5 * math.radians(mission.sonar.beam_width_deg),
        prior_mesh=world.prior_mesh() if mission.safety.enabled else None,
    )
    altimeter = Altimeter(mission.altimeter, world, rngs["altimeter"])
    guard_was_active = False
    max_range = mission.sonar.max_range_m
    mount = (mission.sonar.mount_x_m, mission.sonar.mount_z_m)

    if recorder is not None:
        mapping = mission_to_mapping(mission)
        mapping.pop("plan", None)
        recorder.meta(
            {
                "name": mission.name,
                "type": mission.type,
                "seed": seed,
                "world_source": mission.world.source,
                "dt_s": dt,
                "log_rate_hz": mission.executor.log_rate_hz,
                "offset_m": offset,
                "plane": plane,
                "mission": mapping,
                "plan": None if mission.plan is None else plan_to_mapping(mission.plan),
            }
        )
        recorder.world_mesh(world.mesh)
        if not mission.world.prior.exact:
            # the inaccurate prior the plan was made on (plan --set world.prior.*), beside
            # the truth: both are in the log
            recorder.prior_mesh(world.prior_mesh())
        recorder.plan(_plan_polylines(mission))

    estimates: dict[str, Any] = {}
    est_period = mission.estimation.update_period_s
    log_period = 1.0 / mission.executor.log_rate_hz
    cloud_period = mission.executor.map_cloud_period_s
    expected = ex.planned_s
    limit_t = math.inf if duration_s is None else float(duration_s)
    timeout = ex.mission_timeout_s
    next_est = 0.0
    next_log = 0.0
    next_cloud = cloud_period
    next_progress = 0.0
    events: list[tuple[str, dict[str, Any]]] = ex.events
    counts: dict[str, int] = {}
    true_err: list[float] = []
    est_err: list[float] = []
    k = 0
    t = 0.0
    reason = ""
    true_eta = vehicle.state.eta
    est_eta = nav.eta

    sonar_steps: list[tuple[float, float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def flush_sonar() -> None:
        # fire the beams of the steps since the last flush (one Embree call; the same beams
        # as step by step) and feed them to the map and the log
        if not sonar_steps:
            return
        batch = sonar.step_many(sonar_steps)
        sonar_steps.clear()
        if len(batch):
            local_map.insert(batch)
            if recorder is not None:
                recorder.beams(batch.t, batch.bearing_rad, batch.range_m, plane, mount, max_range)

    def flush_events(at: float) -> None:
        for kind, detail in events:
            counts[kind] = counts.get(kind, 0) + 1
            if recorder is not None:
                recorder.event(at, kind, detail)
        events.clear()

    try:
        while True:
            t = k * dt
            if ex.finished:
                break
            if t >= limit_t - 1e-9:
                reason = "duration_limit"
                break
            if ex.reset_map:
                flush_sonar()  # the beams before the reset are logged, then forgotten
                local_map.reset()
                estimates = {}
                ex.reset_map = False
            nu_ref = ex.step(t, dt, est_eta, estimates)
            evidence = gatherer.gather(t, est_eta, local_map)
            nu_ref = guard.filter(t, nu_ref, est_eta, nav.nu, evidence)
            if guard.active != guard_was_active:
                guard_was_active = guard.active
                if guard.active:
                    events.append(
                        ("safety", {"reason": guard.reason, "gap_m": round(guard.min_gap_m, 3)})
                    )
                else:
                    events.append(("safety_end", {}))
            if guard.abort_reason and not ex.finished and ex.state != "aborted":
                ex.abort(t, guard.abort_reason)
            true0, est0 = true_eta, est_eta
            state1 = vehicle.step(nu_ref, dt, t)
            true_eta = state1.eta
            est_eta = nav.step(state1, vehicle.ground_velocity_f, dt, t + dt)
            sonar_steps.append((t, dt, true0, true_eta, est0, est_eta))
            if altimeter.due(t + dt):
                ping = altimeter.ping(t + dt, true_eta)
                gatherer.observe_altimeter(t + dt, ping.points_body(), est_eta)
            if len(sonar_steps) >= _SONAR_BATCH_STEPS:
                flush_sonar()
            t1 = t + dt
            if t1 >= next_est - 1e-9:
                flush_sonar()
                next_est += est_period
                estimates = estimator.update(local_map, est_eta, t1)
                if recorder is not None and ex.state in ("approach", "follow"):
                    recorder.estimates(t1, estimates)
            is_log = t1 >= next_log - 1e-9
            if t1 >= safety.next_check:
                vn, ve, vd = vehicle.ground_velocity_f
                speed = math.sqrt(vn * vn + ve * ve + vd * vd)
                safety.check(t1, true_eta, speed, float(state1.nu[3]), events)
            if is_log:
                next_log += log_period
                following = ex.state == "follow"
                if following or ex.state == "approach":
                    td = world.following_distance(true_eta, plane, max_range)
                else:
                    td = math.nan
                te = ex.offset_m - td
                if following and math.isfinite(te):
                    true_err.append(te)
                if following and math.isfinite(ex.e_hf_m):
                    est_err.append(ex.e_hf_m)
                if recorder is not None:
                    recorder.telemetry(
                        t1,
                        true_eta,
                        est_eta,
                        {
                            "offset_m": ex.offset_m,
                            "d_m": ex.d_est_m,
                            "e_hf_m": ex.e_hf_m,
                            "slope_rad": ex.slope_rad,
                            "true_d_m": td,
                            "true_e_m": te,
                            "clearance_m": safety.clearance,
                        },
                        {
                            "behaviour": "safety" if guard.active else ex.behaviour,
                            "state": ex.state,
                            "loop": ex.loop_index,
                            "lap": ex.lap,
                        },
                    )
            if recorder is not None and t1 >= next_cloud - 1e-9:
                flush_sonar()
                next_cloud += cloud_period
                recorder.map_cloud(t1, local_map.occupied_points())
            if events:
                flush_events(t1)
            if progress is not None and t1 >= next_progress:
                next_progress += 10.0
                progress(t1, expected, ex.completed_loops, ex.planned_loops, ex.state)
            k += 1
            if t1 > timeout + 10.0 * dt and not ex.finished:
                ex.abort(t1, "mission_timeout")
    except KeyboardInterrupt:
        # the log stays valid: the abort event goes in, run() closes the recorder
        flush_sonar()
        ex.abort(t, "interrupted")
        flush_events(t)
        if recorder is not None:
            recorder.event(t, "end", {"reason": "interrupted", "aborted": True})
        raise
    flush_sonar()
    if events:
        flush_events(t)
    sim_time = k * dt
    if not reason:
        reason = ex.reason
    if ex.state == "aborted" and not reason:
        reason = "aborted"
    aborted = (
        ex.state == "aborted" or ex.completed_loops < ex.planned_loops or reason == "duration_limit"
    )
    if aborted and not reason:
        reason = "loops_not_completed"
    if map_path is not None:
        local_map.write_bt(map_path)
    if recorder is not None:
        recorder.event(sim_time, "end", {"reason": reason or "completed", "aborted": aborted})
        path = recorder.close()
        log_path, log_bytes, log_msgs = str(path), path.stat().st_size, recorder.messages
    else:
        log_path, log_bytes, log_msgs = None, 0, 0
    wall = time.perf_counter() - wall0
    te = np.abs(np.array(true_err)) if true_err else np.array([math.nan])
    ee = np.abs(np.array(est_err)) if est_err else np.array([math.nan])
    return MissionResult(
        name=mission.name,
        type=mission.type,
        seed=seed,
        completed_loops=ex.completed_loops,
        planned_loops=ex.planned_loops,
        collisions=safety.collisions,
        near_misses=safety.near_misses,
        sim_time_s=sim_time,
        wall_time_s=wall,
        real_time_factor=sim_time / wall if wall > 0 else math.inf,
        aborted=aborted,
        reason=reason or "completed",
        rms_true_error_m=float(np.sqrt(np.mean(te**2))),
        max_true_error_m=float(np.max(te)),
        rms_est_error_m=float(np.sqrt(np.mean(ee**2))),
        max_est_error_m=float(np.max(ee)),
        follow_samples=len(true_err),
        turn90=counts.get("turn90", 0),
        recoveries=counts.get("recovery_start", 0),
        ceiling_turns=counts.get("ceiling_turn", 0),
        min_clearance_m=safety.min_clearance,
        log=log_path,
        log_bytes=log_bytes,
        log_messages=log_msgs,
        event_counts=dict(sorted(counts.items())),
    )
