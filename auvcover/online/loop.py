"""The one step loop (paper §6.1 architecture, §7 experiments): it ties the on-line stack
(executor, safety filter, map, estimation), the simulator (true world, vehicle, navigation,
sonar, scoring) and the recorder together.

Each step of ``dt`` (``executor.dt_s``) runs these stages, in the paper's order:

1. **executor**: the latest navigation estimate and profile estimates give a velocity
   setpoint (behaviours → low-level merge with limits); a map reset the executor asked for
   comes first;
2. **safety filter**: the setpoint is limited so that the hull stays clear of what the
   vehicle knows is there (its map, the DVL's bottom-looking pings, the prior it planned on;
   :mod:`auvcover.control.safety`); it never reads the true world;
3. **vehicle**: the dynamics (+ water current) advance the truth;
4. **navigation**: the estimate is updated from the truth (sensor models);
5. **sonar**: the beams of the step are fired against the true world, each stamped with the
   true and estimated pose at its own time; the DVL's bottom-looking beams ping when due;
6. **map**: the beams go into the local map with the estimated per-beam poses.
   Stages 5-6 are deferred until something reads the map (the next profile estimate, map
   cloud or map reset, at most ``_SONAR_BATCH_STEPS`` steps): the beams of the steps since
   are then fired in one Embree call. They, their poses and random draws are exactly
   those of firing step by step, and the map holds the same beams whenever it is read;
   only the per-call overhead is shared (the sonar log then has one ``LaserScan`` per
   batch and sweep direction);
7. **estimation**: every ``estimation.update_period_s`` the regions' profiles are
   re-estimated;
8. **scoring**: the true hull clearance is checked when due (:mod:`auvcover.sim.scoring`);
   it only scores (near misses, collisions, minimum clearance);
9. **recording**: telemetry (with the setpoint flown and, with a prior on board, its
   registration) at ``executor.log_rate_hz``, beams, estimates at the update rate,
   occupied cells every ``executor.map_cloud_period_s`` and events.

Determinism: one ``numpy.random.Generator`` per component (:mod:`auvcover.seeds`); no wall
clock enters the simulation or the log, so the same mission and seed give a byte-identical
log.
"""

from __future__ import annotations

import logging
import math
import os
import time
from typing import Any

import numpy as np

from ..errors import SimulationError
from ..mission.schema import Mission, mission_to_mapping
from ..planning.io import plan_to_mapping
from ..recording.inputs import InputRecorder
from ..recording.writer import Recorder
from ..seeds import component_rngs
from ..sim.altimeter import Altimeter
from ..sim.navigation import Navigation
from ..sim.scoring import ClearanceMonitor
from ..sim.sonar import Sonar
from ..sim.vehicle import Vehicle, VehicleState
from ..sim.world import World, load_world
from .result import MissionResult, Progress
from .stack import OnlineStack

__all__ = ["run", "StepLoop"]

log = logging.getLogger(__name__)

#: the sonar fires the beams of several steps at once when nothing needs them earlier
_SONAR_BATCH_STEPS = 8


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
    wall0 = time.perf_counter()
    try:
        loop = StepLoop(mission, recorder, seed, world, duration_s, progress)
        loop.fly()
        result = loop.finish(wall0, map_path)
    except KeyboardInterrupt:
        if recorder is not None and not recorder.closed:
            recorder.close()
        raise
    except BaseException:
        if recorder is not None and not recorder.closed:
            recorder.close(keep_part=True)
        raise
    return result


class StepLoop:
    """One mission flown step by step: the stages of the module docstring, one method each.

    Parameters
    ----------
    mission : validated mission. recorder : open recorder or None. seed : the run's seed.
    world : prebuilt true world or None. duration_s : simulated-time limit [s] or None.
    progress : progress callback or None.
    """

    def __init__(
        self,
        mission: Mission,
        recorder: Recorder | None,
        seed: int,
        world: World | None,
        duration_s: float | None,
        progress: Progress | None,
    ):
        if mission.type == "coverage" and (mission.plan is None or not mission.plan.loops):
            raise SimulationError("a coverage mission needs a plan with loops", where="plan")
        rngs = component_rngs(seed)
        if world is None:
            world = load_world(mission.world, mission.base_dir, rngs["world"])
        self.mission = mission
        self.recorder = recorder
        self.seed = seed
        self.world = world
        self.progress = progress
        # on-line stack (what runs on the vehicle): the prior it planned on is on board
        prior = world.prior_mesh() if mission.safety.enabled else None
        self.stack = OnlineStack(mission, prior_mesh=prior)
        ex = self.ex = self.stack.executor
        self.plane = ex.plane
        self.dt = mission.executor.dt_s
        # simulator
        eta0 = _initial_pose(mission)
        self.vehicle = Vehicle(
            mission.vehicle, mission.current, rngs["vehicle"], VehicleState(eta0, np.zeros(4))
        )
        self.nav = Navigation(mission.navigation, rngs["navigation"], eta0)
        self.sonar = Sonar(mission.sonar, world, rngs["sonar"])
        self.sonar.set_plane(self.plane)
        self.altimeter = Altimeter(mission.altimeter, world, rngs["altimeter"])
        self.scoring = ClearanceMonitor(mission.vehicle, mission.current, world)
        self.max_range = mission.sonar.max_range_m
        self.mount = (mission.sonar.mount_x_m, mission.sonar.mount_z_m)
        # clocks
        self.log_period = 1.0 / mission.executor.log_rate_hz
        self.cloud_period = mission.executor.map_cloud_period_s
        self.limit_t = math.inf if duration_s is None else float(duration_s)
        self.next_log = 0.0
        self.next_cloud = self.cloud_period
        self.next_progress = 0.0
        # state
        self.events: list[tuple[str, dict[str, Any]]] = ex.events
        self.counts: dict[str, int] = {}
        self.true_err: list[float] = []
        self.est_err: list[float] = []
        self.k = 0
        self.t = 0.0
        self.reason = ""
        self.true_eta = self.vehicle.state.eta
        self.est_eta = self.nav.eta
        #: the setpoint of the latest step (after the safety filter)
        self.nu_ref = np.zeros(4)
        self.sonar_steps: list[tuple[float, float, Any, Any, Any, Any]] = []
        #: the recorder when it also logs the stack's inputs (for replay), else None
        self.inputs = recorder if isinstance(recorder, InputRecorder) else None
        if recorder is not None:
            self.record_header()
        if self.inputs is not None:
            self.inputs.nav_input(0.0, self.est_eta, self.nav.nu)

    # -- the loop -------------------------------------------------------------------------
    def fly(self) -> None:
        """Step until the executor finishes, the duration limit or Ctrl-C."""
        ex, dt = self.ex, self.dt
        try:
            while True:
                t = self.t = self.k * dt
                if ex.finished:
                    break
                if t >= self.limit_t - 1e-9:
                    self.reason = "duration_limit"
                    break
                self.step(t, dt)
                self.k += 1
                self.stack.end_step(t + dt, dt)
        except KeyboardInterrupt:
            # the log stays valid: the abort event goes in, run() closes the recorder
            t = self.t
            self.flush_sonar()
            ex.abort(t, "interrupted")
            self.flush_events(t)
            if self.recorder is not None:
                self.recorder.event(t, "end", {"reason": "interrupted", "aborted": True})
            raise

    def step(self, t: float, dt: float) -> None:
        """One step [t, t + dt), stage by stage."""
        nu_ref = self.executor_stage(t, dt)
        nu_ref = self.nu_ref = self.safety_stage(t, nu_ref)
        true0, est0 = self.true_eta, self.est_eta
        state1 = self.vehicle_stage(nu_ref, t, dt)
        self.navigation_stage(state1, t + dt, dt)
        self.sonar_stage(t, dt, true0, est0)
        t1 = t + dt
        self.estimation_stage(t1)
        self.scoring_stage(t1, state1)
        self.recording_stage(t1)

    # -- stages ---------------------------------------------------------------------------
    def executor_stage(self, t: float, dt: float) -> np.ndarray:
        """A map reset the executor asked for, then its setpoint (4,) for the step."""
        if self.stack.reset_due:
            self.flush_sonar()  # the beams before the reset are logged, then forgotten
            self.stack.reset_map()
        return self.stack.command(t, dt, self.est_eta)

    def safety_stage(self, t: float, nu_ref: np.ndarray) -> np.ndarray:
        """The setpoint made safe from the vehicle's own knowledge (navigation, DVL, map,
        pings, prior)."""
        return self.stack.guard(t, nu_ref, self.est_eta, self.nav.nu)

    def vehicle_stage(self, nu_ref: np.ndarray, t: float, dt: float) -> VehicleState:
        """The true vehicle under ``nu_ref`` over the step."""
        state1 = self.vehicle.step(nu_ref, dt, t)
        self.true_eta = state1.eta
        return state1

    def navigation_stage(self, state1: VehicleState, t1: float, dt: float) -> None:
        """The navigation estimate at the step's end."""
        self.est_eta = self.nav.step(state1, self.vehicle.ground_velocity_f, dt, t1)
        if self.inputs is not None:
            self.inputs.nav_input(t1, self.est_eta, self.nav.nu)

    def sonar_stage(self, t: float, dt: float, true0: np.ndarray, est0: np.ndarray) -> None:
        """Queue the step's beams (fired by :meth:`flush_sonar`, the map stage)."""
        self.sonar_steps.append((t, dt, true0, self.true_eta, est0, self.est_eta))
        if len(self.sonar_steps) >= _SONAR_BATCH_STEPS:
            self.flush_sonar()
        t1 = t + dt
        if self.altimeter.due(t1):
            ping = self.altimeter.ping(t1, self.true_eta)
            self.stack.sense_altimeter(ping, self.est_eta)
            if self.inputs is not None:
                self.inputs.altimeter_input(ping)

    def flush_sonar(self) -> None:
        """Map stage: fire the beams of the steps since the last flush (one Embree call; the
        same beams as step by step) and feed them to the map and the log."""
        if not self.sonar_steps:
            return
        t_end = self.sonar_steps[-1][0] + self.sonar_steps[-1][1]
        batch = self.sonar.step_many(self.sonar_steps)
        self.sonar_steps.clear()
        if len(batch):
            self.stack.sense(batch)
            if self.inputs is not None:
                self.inputs.beams_input(t_end, batch)
            if self.recorder is not None:
                self.recorder.beams(
                    batch.t,
                    batch.bearing_rad,
                    batch.range_m,
                    self.plane,
                    self.mount,
                    self.max_range,
                )

    def estimation_stage(self, t1: float) -> None:
        """Re-estimate the profiles when due (the map gets the pending beams first)."""
        if not self.stack.estimation_due(t1):
            return
        self.flush_sonar()
        estimates = self.stack.estimate(t1, self.est_eta)
        if self.recorder is not None and self.ex.state in ("approach", "follow"):
            self.recorder.estimates(t1, estimates)

    def scoring_stage(self, t1: float, state1: VehicleState) -> None:
        """The true clearance when due (near-miss and collision events): scoring only."""
        if t1 < self.scoring.next_check:
            return
        vn, ve, vd = self.vehicle.ground_velocity_f
        speed = math.sqrt(vn * vn + ve * ve + vd * vd)
        self.scoring.check(t1, self.true_eta, speed, float(state1.nu[3]), self.events)

    def recording_stage(self, t1: float) -> None:
        """Telemetry and following errors at the log rate, map cloud, events, progress."""
        ex = self.ex
        if t1 >= self.next_log - 1e-9:
            self.next_log += self.log_period
            self.record_telemetry(t1)
        if self.recorder is not None and t1 >= self.next_cloud - 1e-9:
            self.flush_sonar()
            self.next_cloud += self.cloud_period
            self.recorder.map_cloud(t1, self.stack.local_map.occupied_points())
        if self.events:
            self.flush_events(t1)
        if self.progress is not None and t1 >= self.next_progress:
            self.next_progress += 10.0
            self.progress(t1, ex.planned_s, ex.completed_loops, ex.planned_loops, ex.state)

    # -- recording ------------------------------------------------------------------------
    def record_header(self) -> None:
        """``/meta``, the true world (and the prior when it differs) and the plan."""
        mission, recorder, ex = self.mission, self.recorder, self.ex
        mapping = mission_to_mapping(mission)
        mapping.pop("plan", None)
        recorder.meta(
            {
                "name": mission.name,
                "type": mission.type,
                "seed": self.seed,
                "world_source": mission.world.source,
                "dt_s": self.dt,
                "log_rate_hz": mission.executor.log_rate_hz,
                "offset_m": mission.offset_m,
                "plane": ex.plane,
                "mission": mapping,
                "plan": None if mission.plan is None else plan_to_mapping(mission.plan),
            }
        )
        recorder.world_mesh(self.world.mesh)
        if not mission.world.prior.exact:
            # the inaccurate prior the plan was made on (plan --set world.prior.*), beside
            # the truth: both are in the log
            recorder.prior_mesh(self.world.prior_mesh())
        recorder.plan(_plan_polylines(mission))

    def record_telemetry(self, t1: float) -> None:
        """The true following error (scored against the true world) and the telemetry."""
        ex = self.ex
        following = ex.state == "follow"
        if following or ex.state == "approach":
            td = self.world.following_distance(self.true_eta, self.plane, self.max_range)
        else:
            td = math.nan
        te = ex.offset_m - td
        if following and math.isfinite(te):
            self.true_err.append(te)
        if following and math.isfinite(ex.e_hf_m):
            self.est_err.append(ex.e_hf_m)
        if self.recorder is not None:
            self.recorder.telemetry(
                t1,
                self.true_eta,
                self.est_eta,
                {
                    "offset_m": ex.offset_m,
                    "d_m": ex.d_est_m,
                    "e_hf_m": ex.e_hf_m,
                    "slope_rad": ex.slope_rad,
                    "true_d_m": td,
                    "true_e_m": te,
                    "clearance_m": self.scoring.clearance,
                },
                {
                    "behaviour": self.stack.behaviour,
                    "state": ex.state,
                    "loop": ex.loop_index,
                    "lap": ex.lap,
                },
            )
            self.recorder.setpoint(t1, self.nu_ref)
            ev = self.stack.evidence
            if ev.has_prior:
                self.recorder.prior_registration(
                    t1, ev.prior_shift, ev.prior_shift_std_m, ev.prior_misfit_m, ev.prior_trusted
                )

    def flush_events(self, at: float) -> None:
        """Count the pending events and log them at ``at``."""
        for kind, detail in self.events:
            self.counts[kind] = self.counts.get(kind, 0) + 1
            if self.recorder is not None:
                self.recorder.event(at, kind, detail)
        self.events.clear()

    # -- end ------------------------------------------------------------------------------
    def finish(self, wall0: float, map_path: str | os.PathLike[str] | None) -> MissionResult:
        """Last beams and events, the ``end`` event, the map file, the result."""
        ex, recorder = self.ex, self.recorder
        self.flush_sonar()
        if self.events:
            self.flush_events(self.t)
        sim_time = self.k * self.dt
        reason = self.reason or ex.reason
        if ex.state == "aborted" and not reason:
            reason = "aborted"
        aborted = (
            ex.state == "aborted"
            or ex.completed_loops < ex.planned_loops
            or reason == "duration_limit"
        )
        if aborted and not reason:
            reason = "loops_not_completed"
        if map_path is not None:
            self.stack.local_map.write_bt(map_path)
        if recorder is not None:
            recorder.event(sim_time, "end", {"reason": reason or "completed", "aborted": aborted})
            path = recorder.close()
            log_path, log_bytes, log_msgs = str(path), path.stat().st_size, recorder.messages
        else:
            log_path, log_bytes, log_msgs = None, 0, 0
        wall = time.perf_counter() - wall0
        te = np.abs(np.array(self.true_err)) if self.true_err else np.array([math.nan])
        ee = np.abs(np.array(self.est_err)) if self.est_err else np.array([math.nan])
        counts = self.counts
        return MissionResult(
            name=self.mission.name,
            type=self.mission.type,
            seed=self.seed,
            completed_loops=ex.completed_loops,
            planned_loops=ex.planned_loops,
            collisions=self.scoring.collisions,
            near_misses=self.scoring.near_misses,
            sim_time_s=sim_time,
            wall_time_s=wall,
            real_time_factor=sim_time / wall if wall > 0 else math.inf,
            aborted=aborted,
            reason=reason or "completed",
            rms_true_error_m=float(np.sqrt(np.mean(te**2))),
            max_true_error_m=float(np.max(te)),
            rms_est_error_m=float(np.sqrt(np.mean(ee**2))),
            max_est_error_m=float(np.max(ee)),
            follow_samples=len(self.true_err),
            turn90=counts.get("turn90", 0),
            recoveries=counts.get("recovery_start", 0),
            ceiling_turns=counts.get("ceiling_turn", 0),
            min_clearance_m=self.scoring.min_clearance,
            log=log_path,
            log_bytes=log_bytes,
            log_messages=log_msgs,
            event_counts=dict(sorted(counts.items())),
        )
