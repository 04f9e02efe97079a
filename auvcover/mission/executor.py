"""The task executor (paper §5.2 and §6.1, METHOD.md §5 "on-line"): a state machine that
flies a mission from the surface to the last loop and back, calling the profile following
modules. It sees only the navigation estimate and the profile estimates, never the truth.

Coverage missions (``type: coverage``), states and rules:

``dive`` / ``transit``
    Fly the waypoints of ``plan.transits[i]`` (``dive`` for the first one, from the launch
    point at the surface) in straight 3D segments at ``vehicle.transit_speed_mps``. A waypoint
    is reached when the estimated position is within ``executor.waypoint_tolerance_m``. On
    legs longer than ``executor.transit_face_distance_m`` the vehicle faces its direction of
    travel; within that distance of the loop's start point it turns to the loop's
    ``start_heading`` (facing the structure). On that last leg, as soon as the front region
    detects a profile closer than δh + ``executor.approach_engage_margin_m`` while the depth
    is within ``executor.approach_depth_tolerance_m`` of the loop's (or closer than δh at
    any depth), the transit ends and ``approach`` begins: the start point was planned on
    the prior and is reached by dead reckoning, the real structure is what counts. Cells
    mapped higher up a flank read farther than the flank is at the loop's depth, which is
    why a far-ish profile counts only once at depth. The approach hovers until the depth is
    within that tolerance, then starts with a cleared local map and hovers for
    ``executor.approach_wait_sweeps`` sonar sweeps before creeping.
    The local map is also reset at the start of each transit: cells of the previous level
    would only mislead the regions. **(choice)** A transit that comes less than
    ``executor.stall_m`` closer to its waypoint in ``executor.stall_s`` is held (the safety
    filter, against what the plan did not have): it turns back along the vehicle's own
    track since its last approach began, the way in, which was free (``transit_blocked``),
    then flies the transit's planned waypoints again; held on that way too, the mission is
    aborted (``transit_blocked``) with the vehicle holding where it is. A dev pilings run
    left a blocked loop backwards along its path and was held among the piles for 3700 s.
``approach``
    At the start point and depth: while the front region detects nothing, creep forward at
    ``executor.approach_speed_mps`` holding the start heading; once it detects a profile, the
    surge and yaw PIs of the horizontal follower regulate to δh (no sway) until ``|e_hf|`` and
    ``|atan a|`` are within the follower's tolerances, which starts ``follow``. **(choice)**
    The prior put the structure δh ahead of the start point, well inside the front region's
    reach: if the vehicle has crept δh beyond the start point and still sees nothing, the
    structure is not where the prior says (the narrow tip of a section, a shifted prior), and
    ``follow`` begins on the planned path (``path_start``, reason ``not_found``; see below)
    instead of creeping on into open water. After ``executor.approach_timeout_s`` the loop
    is skipped (``approach_timeout``).
``follow``
    The horizontal follower (§4.1) with depth hold at the loop's depth. Loop closure is
    decided from the navigation estimate, relative to the *estimated position where
    following began*, p0, and the heading there, ψ0 (not the planned start point, which
    lies on the prior's path and may be off the real one). A lap is complete when all of:

    1. the vehicle has been along at least ``closure_min_fraction`` of the loop's planned
       path this lap: the path is cut into ``PATH_BIN_M`` bins, and a bin is *seen* when the
       projection of the estimated position on the path sweeps it with the vehicle within Ω
       of the path (see :meth:`CoverageExecutor._progress`);
    2. the vehicle is back: either within ``closure_radius_m`` of p0, or it crosses the *start
       gate*, the segment through p0 along ψ0 of half-length 2 × ``closure_radius_m``, in the
       direction of advance (port → starboard side of the gate).

    (1) keeps a loop that passes near its own start, and the first metres of the lap, from
    closing early; the gate in (2) catches a return that misses the closure circle
    (different offset on the way back, navigation drift). Progress along the path, not a
    distance from p0, says the vehicle has been round: a loop about a mast or a pile is
    smaller than any fixed distance (a dev wreck's 3.5 m across went round its path for
    3500 s without ever being 2 × ``closure_radius_m`` from p0). For the same reason the
    circle and the gate shrink on a small loop: their radius is ``closure_radius_m`` or half
    the radius of a circle as long as the loop, whichever is smaller (2 m on a loop 9.4 m
    round would close it at 0.83 of a turn). **(choice)** A lap
    is also complete when the whole path has been seen with the vehicle beyond the gate's
    reach (farther than 2 × ``closure_radius_m`` from p0): following began off the path and
    comes back along another line (a real face away from where the prior put it). Near p0
    the gate decides, so a lap ends where it began (in a tank, after its last corner's
    turn). ``executor.laps`` laps are flown per closed loop. An open edge (``closed: false``) is followed until the
    estimated position is within ``closure_radius_m`` of the path's last point (after (1) with
    half the fraction), or until the follower gives up its recovery circle (the
    profile ended). A loop not finished within ``executor.loop_timeout_s`` (or
    ``timeout_factor`` × its planned duration, if longer) is abandoned (``loop_timeout``).
    **(choice)** When the follower's recovery circle gives up (``profile_lost``) on a closed
    loop, the vehicle flies the loop's planned path (behaviour ``path``, ``path_start``):
    towards the point ``waypoint_slow_radius_m`` ahead of its projection on the path, at the
    sway speed and depth hold, facing the structure (the path's direction less 90°), until
    the front region sees a frontal profile (``path_end``), when the follower takes over
    again. **(choice)** The same when the follower is stalled: in ``executor.stall_s`` it has
    seen less than ``executor.stall_m`` of path it had not seen this lap. Held in place (the
    safety filter holding it off rock the sonar's plane does not show while the follower's
    δ pulls it back), in a pocket, or going round and round a block that the plan's hull
    band joins to the next (it moves, but over path it has already been along). Farther
    than Ω from the path during the window it follows a face the plan does not have, and
    the path is no way on from there: only moving less than ``stall_m`` counts. The path
    is then flown until ``executor.stall_path_m`` of path not yet seen has been (reason
    ``stalled``). Stalled on the path itself (its projection advanced less than ``stall_m``:
    rock the prior does not have, held off by the filter), the vehicle flies it ``stall_m``
    farther out per stall, up to Ω (``path_detour``); stalled Ω out, the loop is blocked
    (``loop_blocked``): the vehicle leaves it backwards along its path, the way it came,
    which was free, instead of waiting for the loop's timeout pinned where it stands (a dev
    pilings run was held among the piles for 3400 s). The stall window runs on across the
    switches between the follower and the path: restarted at each, it was never found
    stalled when the front detection flickered at one place (a dev pilings world: 193
    path_start / path_end pairs in 350 s, the vehicle within a metre of one spot). The prior
    is the one map of the whole loop the vehicle has; the loop's closure rules go on
    counting meanwhile. From an abandoned loop the vehicle first returns to the loop's end along its planned path
    (``way_back``), since the next transit, or the ascent after the last loop, was planned
    from there. The way back is flown as a transit, with its stall check and retrace: the
    one before the ascent too (a breakwater's blocked last loop was held on its way back by
    the safety filter for 13 000 s, to the mission's timeout); its retrace ends where the
    last approach began, the loop's start, and the ascent starts there.
``surface``
    After the last loop, rise vertically at transit speed holding the heading until the
    estimated depth is shallower than ``executor.surface_depth_m``, then ``done``. While a
    ``ceiling`` region detects something above (vertical missions), move horizontally back
    towards the transect's start point first (the way in, which was free; moving forward
    could be into the wall the overhang hangs from).

Transect missions (``type: transect``, vertical following, the paper's C-object run):
``dive`` vertically from the surface above ``transect.start_ne_m`` to ``start_depth_m``
holding ``heading_deg``, then ``follow`` with the vertical follower (§4.2) until the
estimated position has advanced ``transect.length_m`` along the heading from the start point
(horizontal, projected on the heading), then ``surface``. **(choice)** Not the path length
travelled: that depends on the structure's relief and on how often the behaviours hand over
(a 60 m path ended anywhere between the top's middle and beyond its far edge on the C
object's seeds), while the along-track end is a place the user picks on the chart. Under a
ceiling the vehicle moves back (turned 180°), which the projection counts backwards. While
following, a cross-track hold (:class:`~auvcover.control.hold.CrossTrackHold`) commands the
sway, which the vertical follower leaves free, to keep the vehicle on the transect's line
against the current. The transect counts as the mission's one loop.

The mission is aborted (``aborted``) after ``executor.mission_timeout_s``, or
``timeout_factor`` × its planned duration if that is longer.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from ..control.hold import CrossTrackHold, DepthHold, goto_setpoint, heading_rate
from ..control.horizontal import RECOVERY, HorizontalFollower
from ..control.setpoint import Setpoint, merge_setpoints, vehicle_limits
from ..control.vertical import VerticalFollower
from ..errors import MissionError
from ..planning.types import Loop
from .schema import MAX_SIMULATED_STEPS, Mission

__all__ = [
    "check_run_budget",
    "Undetected",
    "UNDETECTED",
    "Executor",
    "CoverageExecutor",
    "TransectExecutor",
    "make_executor",
    "STATES",
]

STATES = ("dive", "approach", "follow", "transit", "surface", "done", "aborted")
_NAN = float("nan")
#: the planned path's progress bins [m] (loop closure and stalls, see ``follow``)
PATH_BIN_M = 0.1
#: the progress along the path is updated each time the vehicle has moved this far [m]
#: (a projection on a 3.8 km loop's path costs 1.5 ms: not every 0.1 s step)
PROGRESS_STEP_M = 0.25
#: the vehicle's own track since its last approach is kept at this spacing [m] (a transit
#: held in place retraces it: the way in was free)
TRAIL_STEP_M = 0.5


@dataclass(frozen=True)
class Undetected:
    """Estimate placeholder before a region's first update."""

    region: str = ""
    t: float = _NAN
    a: float = _NAN
    b: float = _NAN
    d: float = _NAN
    n: int = 0
    t_newest: float = _NAN
    detected: bool = False
    d_near: float = _NAN
    span: float = 0.0


UNDETECTED = Undetected()


class _Window:
    """A check made once per ``period`` [s] against the state at the window's start: the
    stall checks of the transit (distance to the waypoint) and of the following (progress
    along the path) share it."""

    def __init__(self, period: float, ref: Any) -> None:
        self.period = period
        self.t0 = 0.0
        self.ref = ref

    def restart(self, t: float, ref: Any) -> None:
        """A new window from ``t``, with the state ``ref`` then."""
        self.t0, self.ref = t, ref

    def elapsed(self, t: float) -> bool:
        return t - self.t0 >= self.period

    def roll(self, t: float, ref: Any) -> Any:
        """The window's start state; a new window starts at ``t`` with ``ref``."""
        prev = self.ref
        self.restart(t, ref)
        return prev


class Executor(ABC):
    """Common parts: state, events, telemetry of the active follower, limits.

    Attributes
    ----------
    state : one of :data:`STATES`.
    behaviour : name of the active behaviour (``dive``, ``transit``, ``approach``,
        ``follow``, ``turn90``, ``recovery``, ``bottom``, ``cliff``, ``ceiling``, ``search``,
        ``turn180``, ``lip``, ``surface``, ``done``).
    loop_index : index in ``plan.loops`` (-1 outside loops); lap : lap being flown.
    plane : following plane, ``"horizontal"`` or ``"vertical"`` (sonar and true distance).
    offset_m, d_est_m, e_hf_m, slope_rad : δ in force and the active region's d̂, δ − d̂ and
        atan(a) (NaN when not following).
    completed_loops, planned_loops : counts.
    reset_map : set when the runner should clear the local map (read and cleared by it).
    events : ``(kind, detail)`` list, drained by the runner.
    """

    plane = "horizontal"

    def __init__(self, mission: Mission):
        self.mission = mission
        self.cfg = mission.executor
        self.state = "dive"
        self.behaviour = "dive"
        self.loop_index = -1
        self.lap = 0
        self.completed_loops = 0
        self.planned_loops = 0
        self.offset_m = _NAN
        self.d_est_m = _NAN
        self.e_hf_m = _NAN
        self.slope_rad = _NAN
        self.reset_map = False
        self.reason = ""
        self.events: list[tuple[str, dict[str, Any]]] = []
        self._limits = vehicle_limits(mission.vehicle)
        #: the mission's planned duration [s] (:func:`expected_duration`)
        self.planned_s = expected_duration(mission)
        #: the mission is aborted after this long [s] (``mission_timeout_s`` or more)
        self.mission_timeout_s = self._timeout(self.cfg.mission_timeout_s, self.planned_s)
        dc = mission.control.depth
        self._heading_kp = dc.heading_kp
        self._r_max = math.radians(dc.heading_rate_max_degps)
        self.depth_hold = DepthHold(dc, mission.vehicle.max_heave_mps)
        self._speed = mission.vehicle.transit_speed_mps
        #: horizontal point (north, east) [m] to move towards when surfacing under an overhang
        self._way_out: tuple[float, float] | None = None
        son = mission.sonar
        #: time for the sonar to cover its sector once [s]
        self._sweep_s = son.sector_period_s if son.model == "scanning" else son.multibeam_period_s
        self._t_blind = -math.inf

    @property
    def finished(self) -> bool:
        return self.state in ("done", "aborted")

    def _set_state(self, state: str, t: float, **detail: Any) -> None:
        if state != self.state:
            self.events.append(("state", {"from": self.state, "to": state, **detail}))
            self.state = state

    def _clear_following(self) -> None:
        self.offset_m = self.d_est_m = self.e_hf_m = self.slope_rad = _NAN

    def _merge(self, *sps: Setpoint) -> np.ndarray:
        return merge_setpoints(sps, self._limits)

    def _goto(
        self,
        eta: np.ndarray,
        target: tuple[float, float, float] | np.ndarray,
        speed_mps: float,
        psi_ref: float,
    ) -> Setpoint:
        """:func:`~auvcover.control.hold.goto_setpoint` towards ``target`` (north, east,
        depth [m]) with the executor's heading gains and ``waypoint_slow_radius_m``."""
        return goto_setpoint(
            (float(eta[0]), float(eta[1]), float(eta[2]), float(eta[3])),
            (float(target[0]), float(target[1]), float(target[2])),
            speed_mps,
            psi_ref,
            self._heading_kp,
            self._r_max,
            self.cfg.waypoint_slow_radius_m,
        )

    def abort(self, t: float, reason: str) -> None:
        """Stop the mission (the runner keeps the vehicle hovering)."""
        if self.finished:
            return
        self.reason = reason
        self.events.append(("abort", {"reason": reason}))
        self._set_state("aborted", t)
        self.behaviour = "aborted"
        self._clear_following()

    def _surface(self, eta: np.ndarray, dt: float, est: dict[str, Any] | None = None) -> np.ndarray:
        self.behaviour = "surface"
        r = heading_rate(self._surface_heading, float(eta[3]), self._heading_kp, self._r_max)
        ceiling = (est or {}).get("ceiling", UNDETECTED)
        if ceiling.detected and self._way_out is not None:
            # under an overhang (vertical missions map what is above): move out first, back
            # towards the transect's start (the way in, known to be free), not forward (which
            # may be into the wall the overhang hangs from)
            way_out = (self._way_out[0], self._way_out[1], float(eta[2]))
            return self._merge(self._goto(eta, way_out, self._speed, self._surface_heading))
        w = -self._speed
        if float(eta[2]) < self.cfg.surface_depth_m:
            self._set_state("done", 0.0)
            self.behaviour = "done"
            self.events.append(("mission_complete", {"completed_loops": self.completed_loops}))
            return np.zeros(4)
        return self._merge(Setpoint(0.0, 0.0, w, r, "surface"))

    def step(self, t: float, dt: float, eta: np.ndarray, estimates: dict[str, Any]) -> np.ndarray:
        """One decision: the velocity setpoint (4,) u, v, w [m/s], r [rad/s] for the vehicle.

        Parameters
        ----------
        t : time [s]; dt : step [s].
        eta : (4,) navigation estimate n, e, d [m], ψ [rad].
        estimates : region name → latest profile estimate (missing regions: undetected).
        """
        if self.finished:
            return np.zeros(4)
        if t >= self.mission_timeout_s:
            self.abort(t, "mission_timeout")
            return np.zeros(4)
        return self._step(t, dt, eta, estimates)

    def _timeout(self, base_s: float, planned_s: float) -> float:
        """A timeout [s]: ``base_s``, or ``timeout_factor`` × the planned ``planned_s`` if longer."""
        return max(base_s, self.cfg.timeout_factor * planned_s)

    @abstractmethod
    def _step(self, t: float, dt: float, eta: np.ndarray, estimates: dict[str, Any]) -> np.ndarray:
        """The state machine of the mission type."""


def expected_duration(mission: Mission) -> float:
    """Planned duration of ``mission`` [s]: the plan's estimate × laps, or the transect's
    length at the advance speed."""
    if mission.plan is not None:
        if mission.plan.estimated_duration_s > 0:
            return mission.plan.estimated_duration_s * mission.executor.laps
        speed = mission.control.horizontal.sway_speed_mps
        return sum(lp.length_m for lp in mission.plan.loops) * mission.executor.laps / speed
    return mission.transect.length_m / mission.control.vertical.advance_speed_mps


class CoverageExecutor(Executor):
    """Coverage missions: dive, approach, follow (×laps), transit … surface. See module doc."""

    plane = "horizontal"

    def __init__(self, mission: Mission):
        super().__init__(mission)
        plan = mission.plan
        if plan is None:
            raise ValueError("a coverage mission needs a plan")
        self.plan = plan
        self.planned_loops = len(plan.loops)
        hc = mission.control.horizontal
        self.follower = HorizontalFollower(hc, offset_m=mission.offset_m)
        self._path_recovery = hc.recovery == "path"
        self.loop_index = 0
        self._surface_heading = plan.loops[0].start_heading_rad
        #: the navigation estimate's track since the last approach began (TRAIL_STEP_M apart)
        self._trail: list[tuple[float, float, float]] = []
        self._retracing = False
        #: the transit's stall window: (distance to the waypoint, its index) at its start
        self._transit_window = _Window(mission.executor.stall_s, (math.inf, 0))
        self._tracking = False
        self._detour_m = 0.0
        # progress along the loop's planned path (see _progress)
        self._seen = np.zeros(1, dtype=bool)
        self._seen_n = 0
        self._new_bins = 0
        self._track_until_bins = 0
        self._advance_m = 0.0
        self._s_prev = 0.0
        self._prog_p = (0.0, 0.0)
        self._away = False
        #: the following's stall window: (new path bins, advance, position) at its start
        self._stall = _Window(mission.executor.stall_s, (0, 0.0, (0.0, 0.0)))
        self._begin_transit(0, 0.0, first=True)

    # -- transit / dive -------------------------------------------------------------------
    def _waypoints(self, i: int) -> np.ndarray:
        loop = self.plan.loops[i]
        end = np.array([loop.start[0], loop.start[1], loop.depth_m])
        if i < len(self.plan.transits) and len(self.plan.transits[i].waypoints):
            wp = np.asarray(self.plan.transits[i].waypoints, dtype=float)
            if np.linalg.norm(wp[-1] - end) > 1e-6:
                wp = np.vstack([wp, end])
            return wp
        return end[None, :]

    def _begin_transit(
        self, i: int, t: float, first: bool = False, way_back: np.ndarray | None = None
    ) -> None:
        self.loop_index = i
        self.lap = 0
        self._wp = self._waypoints(i)
        # the first waypoint of a transit is where the previous one ended; skip it unless it
        # is the only one
        self._wp_i = 1 if len(self._wp) > 1 else 0
        if way_back is not None and len(way_back):
            # an abandoned loop: back to its end along its path first, then the transit
            self._wp = np.vstack([way_back, self._wp[self._wp_i :]])
            self._wp_i = 0
            self.events.append(("way_back", {"waypoints": len(way_back)}))
        self._t_phase = t
        self._transit_window.restart(t, (math.inf, self._wp_i))
        self._retracing = False
        self.reset_map = True
        self.follower.reset()
        self._clear_following()
        state = "dive" if first else "transit"
        self._set_state(state, t, loop=i)
        self.behaviour = state
        self.events.append(("transit_start", {"loop": i, "waypoints": len(self._wp)}))

    def _transit_stalled(self, t: float, eta: np.ndarray) -> bool:
        """Less than ``stall_m`` closer to the same waypoint in ``stall_s`` (checked once per
        window): the safety filter holds the vehicle off something its plan did not have."""
        if not self._transit_window.elapsed(t):
            return False
        d = float(np.linalg.norm(self._wp[self._wp_i] - eta[:3]))
        d0, i0 = self._transit_window.roll(t, (d, self._wp_i))
        return i0 == self._wp_i and d0 - d < self.cfg.stall_m

    def _retrace(self, t: float, eta: np.ndarray) -> bool:
        """A held transit goes back along the vehicle's own track to where its last approach
        began (the way in was free), then on with the transit's planned waypoints. Held while
        retracing too, or with no track to retrace, the mission is aborted (``transit_blocked``):
        the vehicle holds where it is rather than push on. Returns False when aborted."""
        if self._retracing or len(self._trail) < 2:
            self.abort(t, "transit_blocked")
            return False
        back = np.asarray(self._trail[::-1], dtype=float)
        if len(back) > 2:
            back = np.asarray(shapely.simplify(shapely.LineString(back), 0.25).coords)
        if self.state == "surface":
            # the way back before the ascent: the retraced track ends where the last
            # approach began, the last loop's start, which a closed loop ends at too
            loop, rest = len(self.plan.loops) - 1, np.empty((0, 3))
        else:
            # the planned waypoints still to fly that are not the way back along the path
            loop, planned = self.loop_index, self._waypoints(self.loop_index)
            rest = planned[1:] if len(planned) > 1 else planned
        self._wp = np.vstack([back, rest])
        self._wp_i = 0
        self._retracing = True
        self._transit_window.restart(t, (math.inf, 0))
        self.events.append(("transit_blocked", {"loop": loop, "retrace": len(back)}))
        return True

    def _transit(self, t: float, dt: float, eta: np.ndarray, est: dict[str, Any]) -> np.ndarray:
        if self._transit_stalled(t, eta) and not self._retrace(t, eta):
            return np.zeros(4)
        loop = self.plan.loops[self.loop_index]
        target = self._wp[self._wp_i]
        pos = eta[:3]
        last_leg = self._wp_i == len(self._wp) - 1
        front = est.get("front", UNDETECTED)
        if (
            last_leg
            and front.detected
            and float(front.d) < self.follower.offset_m + self.cfg.approach_engage_margin_m
            and (
                abs(float(eta[2]) - loop.depth_m) <= self.cfg.approach_depth_tolerance_m
                or float(front.d) < self.follower.offset_m
            )
            and math.hypot(target[0] - eta[0], target[1] - eta[1])
            <= self.cfg.transit_face_distance_m
        ):
            # the real structure is already at about δh: the start point (planned on the
            # prior, reached by dead reckoning) does not matter any more
            self._begin_approach(t)
            return self._approach(t, dt, eta, {})
        if np.linalg.norm(target - pos) <= self.cfg.waypoint_tolerance_m:
            if self._wp_i + 1 < len(self._wp):
                self._wp_i += 1
                target = self._wp[self._wp_i]
            else:
                self._begin_approach(t)
                return self._approach(t, dt, eta, {})
        end = self._wp[-1]
        horiz = math.hypot(target[0] - eta[0], target[1] - eta[1])
        near_end = math.hypot(end[0] - eta[0], end[1] - eta[1]) <= self.cfg.transit_face_distance_m
        if horiz > self.cfg.transit_face_distance_m and not near_end:
            psi_ref = math.atan2(target[1] - eta[1], target[0] - eta[0])
        else:
            psi_ref = loop.start_heading_rad
        return self._merge(self._goto(eta, target, self._speed, psi_ref))

    # -- approach -------------------------------------------------------------------------
    def _begin_approach(self, t: float) -> None:
        self._trail = []
        self._set_state("approach", t, loop=self.loop_index)
        self.behaviour = "approach"
        self._t_phase = t
        # the cells mapped during the descent lie at other depths (a flank is farther up
        # the slope): start the loop's map afresh and give the sonar time to refill it
        self.reset_map = True
        self._t_blind = t + self.cfg.approach_wait_sweeps * self._sweep_s
        self.follower.reset()
        self.depth_hold.reset()

    def _approach(self, t: float, dt: float, eta: np.ndarray, est: dict[str, Any]) -> np.ndarray:
        loop = self.plan.loops[self.loop_index]
        self.behaviour = "approach"
        if t - self._t_phase > self.cfg.approach_timeout_s:
            self.events.append(("approach_timeout", {"loop": self.loop_index}))
            self._next_loop(t)
            return np.zeros(4)
        w = self.depth_hold.step(loop.depth_m, float(eta[2]), dt)
        front = est.get("front", UNDETECTED)
        self.offset_m = self.follower.offset_m
        if abs(float(eta[2]) - loop.depth_m) > self.cfg.approach_depth_tolerance_m:
            # still changing depth (the transit ended early): hover until at depth, keeping
            # the map empty, since cells mapped at other depths misplace the profile
            r = heading_rate(loop.start_heading_rad, float(eta[3]), self._heading_kp, self._r_max)
            self.reset_map = True
            self._t_blind = t + self.cfg.approach_wait_sweeps * self._sweep_s
            self.d_est_m = self.e_hf_m = self.slope_rad = _NAN
            return self._merge(Setpoint(0.0, 0.0, w, r, "approach"))
        if not front.detected:
            crept = math.hypot(float(eta[0]) - loop.start[0], float(eta[1]) - loop.start[1])
            if t >= self._t_blind and crept > self.follower.offset_m:
                # the structure is not where the prior puts it (δh ahead of the start point,
                # well inside the front region's reach): crept δh farther, the vehicle goes
                # along the planned path until the sonar finds the profile
                self._begin_follow(t, eta, reason="not_found")
                return self._follow(t, dt, eta, est)
            r = heading_rate(loop.start_heading_rad, float(eta[3]), self._heading_kp, self._r_max)
            self.d_est_m = self.e_hf_m = self.slope_rad = _NAN
            u = self.cfg.approach_speed_mps if t >= self._t_blind else 0.0
            return self._merge(Setpoint(u, 0.0, w, r, "approach"))
        u, r, ok = self.follower.regulate(front, dt)
        self.d_est_m = float(front.d)
        self.e_hf_m = self.follower.e_hf
        self.slope_rad = self.follower.slope
        if ok:
            self._begin_follow(t, eta)
        return self._merge(Setpoint(u, 0.0, w, r, "approach"))

    # -- follow ---------------------------------------------------------------------------
    def _begin_follow(self, t: float, eta: np.ndarray, reason: str = "") -> None:
        self._set_state("follow", t, loop=self.loop_index)
        self.behaviour = "follow"
        self._t_loop = t
        loop = self.plan.loops[self.loop_index]
        self._path_line = shapely.LineString(np.asarray(loop.path, dtype=float))
        self._tracking = False
        # plain floats: the closure test runs every step
        self._p0 = (float(eta[0]), float(eta[1]))
        self._seen = np.zeros(max(1, math.ceil(self._path_line.length / PATH_BIN_M)), bool)
        self._new_bins = 0
        self._advance_m = 0.0
        self._prog_p = self._p0
        self._s_prev = self._path_line.project(shapely.Point(self._p0))
        psi0 = float(eta[3])
        self._fwd0 = (math.cos(psi0), math.sin(psi0))
        self._stbd0 = (-math.sin(psi0), math.cos(psi0))
        self._begin_lap(t)
        self.events.append(
            (
                "loop_start",
                {
                    "loop": self.loop_index,
                    "depth_m": round(self.plan.loops[self.loop_index].depth_m, 3),
                },
            )
        )
        self._restart_stall_window(t)
        if reason:
            self._begin_tracking(t, reason)

    def _begin_tracking(self, t: float, reason: str, at_least_m: float = 0.0) -> None:
        """Fly the loop's planned path until the sonar finds the profile again (and the
        vehicle has come past ``at_least_m`` of path it had not yet been along this lap)."""
        self._tracking = True
        self._track_until_bins = self._new_bins + math.ceil(at_least_m / PATH_BIN_M)
        self._detour_m = 0.0
        self.follower.reset()
        self.events.append(("path_start", {"loop": self.loop_index, "reason": reason}))

    def _progress(self, p: tuple[float, float], closed: bool) -> None:
        """Progress along the loop's planned path, from the navigation estimate ``p``.

        The path is cut into ``PATH_BIN_M`` bins. A step of ``p``'s projection on the path
        (from the last one) moves ``_advance_m`` on by its signed length, and marks the bins
        it sweeps *seen* this lap while ``p`` is within Ω of the path (between the path and
        the prior's profile, or as far outside: the real structure is within Ω of where the
        prior puts it). A step longer than Ω is the projection jumping to another part of
        the path (across a neck the plan's hull band closed), not motion along it, and
        counts for neither. Updated every ``PROGRESS_STEP_M`` of motion."""
        if math.hypot(p[0] - self._prog_p[0], p[1] - self._prog_p[1]) < PROGRESS_STEP_M:
            return
        self._prog_p = p
        line = self._path_line
        pt = shapely.Point(p)
        s = line.project(pt)
        omega = self.mission.offset_m
        length = line.length
        ds = s - self._s_prev
        if closed:
            ds = (ds + 0.5 * length) % length - 0.5 * length
        near = line.distance(pt) <= omega
        self._away = self._away or not near
        if abs(ds) <= omega:
            self._advance_m += ds
            if near:
                n = len(self._seen)
                lo, hi = sorted((self._s_prev, self._s_prev + ds))
                i0, i1 = int(lo // PATH_BIN_M), int(hi // PATH_BIN_M) + 1
                idx = np.arange(i0, i1) % n if closed else np.arange(max(i0, 0), min(i1, n))
                new = int(np.count_nonzero(~self._seen[idx]))
                if new:
                    self._seen[idx] = True
                    self._seen_n += new
                    self._new_bins += new
        self._s_prev = s

    @property
    def _seen_fraction(self) -> float:
        """The share of the loop's planned path seen this lap."""
        return self._seen_n / len(self._seen)

    def _at_end(self, loop: Loop, p: tuple[float, float]) -> bool:
        """``p`` is within ``closure_radius_m`` of the loop's planned end."""
        end = loop.path[-1]
        return math.hypot(p[0] - end[0], p[1] - end[1]) <= self.cfg.closure_radius_m

    def _restart_stall_window(self, t: float) -> None:
        self._stall.restart(t, (self._new_bins, self._advance_m, self._last_p))
        self._away = False

    def _stalled(self, t: float) -> bool:
        """No progress along the planned path over the last ``stall_s`` (checked once per
        window). Following: less than ``stall_m`` of path not seen before this lap, i.e.
        held in place by the safety filter against rock the sonar's plane does not show
        (the follower's δ pulls it back as fast as the filter pushes it off), caught in a
        pocket, or going round a part of the structure it has already followed (a block the
        plan's hull band joins to the next). Away from the path (farther than Ω at some time
        in the window) the follower is on a face the plan does not have, where the path is
        no way on: there only moving less than ``stall_m`` counts. On the path: its
        projection advanced less than ``stall_m``."""
        if not self._stall.elapsed(t):
            return False
        n0, a0, p0 = self._stall.ref
        away = self._away
        self._restart_stall_window(t)
        cfg = self.cfg
        if self._tracking:
            return self._advance_m - a0 < cfg.stall_m
        if (self._new_bins - n0) * PATH_BIN_M >= cfg.stall_m:
            return False
        p = self._last_p
        return not away or math.hypot(p[0] - p0[0], p[1] - p0[1]) < cfg.stall_m

    def _path_at(self, s: float) -> tuple[tuple[float, float], float]:
        """The point of the loop's path at arc length ``s`` [m] (wrapped on a closed loop,
        clipped on an open one) and the path's direction there [rad]."""
        line = self._path_line
        length = line.length
        closed = self.plan.loops[self.loop_index].closed
        s = s % length if closed else min(max(s, 0.0), length)
        a = s if closed else min(s, length - 0.5)
        b = (a + 0.5) % length if closed else min(a + 0.5, length)
        pa, pb = line.interpolate(a), line.interpolate(b)
        p = pa if a == s else line.interpolate(s)
        return (p.x, p.y), math.atan2(pb.y - pa.y, pb.x - pa.x)

    def _path_found(self, t: float, front: Any) -> bool:
        """While on the path: the front region sees a frontal profile, so the follower
        takes over again (``path_end``)."""
        f = self.follower
        if self._new_bins < self._track_until_bins or not f.frontal(front):
            return False
        self._tracking = False
        f.reset()
        self.events.append(("path_end", {"loop": self.loop_index, "d_m": round(front.d, 3)}))
        return True

    def _track_path(self, loop: Loop, eta: np.ndarray, w: float) -> np.ndarray:
        """Along the loop's planned path (Ω off the prior: the line the plan checked for
        clearance) facing the structure at the sway speed, ``_detour_m`` farther out."""
        look = self.cfg.waypoint_slow_radius_m
        s0 = self._path_line.project(shapely.Point(float(eta[0]), float(eta[1])))
        p, track = self._path_at(s0 + look)
        if self._detour_m:
            # the structure lies to the left of the track: out is to its right
            p = (
                p[0] - self._detour_m * math.sin(track),
                p[1] + self._detour_m * math.cos(track),
            )
        sway = self.mission.control.horizontal.sway_speed_mps
        # facing the structure
        sp = self._goto(eta, (p[0], p[1], loop.depth_m), sway, track - 0.5 * math.pi)
        self.behaviour = "path"
        return self._merge(Setpoint(sp.u, sp.v, _NAN, sp.r, "path"), Setpoint(w=w, source="depth"))

    def _begin_lap(self, t: float) -> None:
        self._travelled = 0.0
        self._seen[:] = False
        self._seen_n = 0
        self._last_p = self._p0
        self._lat_prev = 0.0

    def _closure(self, loop: Loop, p: tuple[float, float]) -> bool:
        cfg = self.cfg
        rx, ry = p[0] - self._p0[0], p[1] - self._p0[1]
        dist = math.hypot(rx, ry)
        lat = rx * self._stbd0[0] + ry * self._stbd0[1]
        along = rx * self._fwd0[0] + ry * self._fwd0[1]
        # a tolerance on where the lap returns, small against the loop itself: at most half
        # the radius of a circle as long as the loop (a mast's loop is a few metres round)
        radius = min(cfg.closure_radius_m, 0.25 * loop.length_m / math.pi)
        crossed = self._lat_prev < 0.0 <= lat and abs(along) <= 2.0 * radius
        self._lat_prev = lat
        seen = self._seen_fraction
        if seen >= 1.0 and dist > 2.0 * radius:
            # the whole planned path has been seen this lap, and the vehicle is beyond the
            # start gate's reach: the gate cannot close it
            return True
        if loop.closed:
            if seen < cfg.closure_min_fraction:
                return False
            return dist <= radius or crossed
        if seen < 0.5 * cfg.closure_min_fraction:
            return False
        return self._at_end(loop, p)

    def _follow(self, t: float, dt: float, eta: np.ndarray, est: dict[str, Any]) -> np.ndarray:
        loop = self.plan.loops[self.loop_index]
        p = (float(eta[0]), float(eta[1]))
        self._travelled += math.hypot(p[0] - self._last_p[0], p[1] - self._last_p[1])
        self._last_p = p
        self._progress(p, loop.closed)
        if t - self._t_loop > self._loop_timeout(loop):
            self.events.append(("loop_timeout", {"loop": self.loop_index, "lap": self.lap}))
            self._next_loop(t, way_back=self._way_back(loop, eta))
            return np.zeros(4)
        if self._closure(loop, p):
            self.events.append(
                (
                    "loop_complete",
                    {
                        "loop": self.loop_index,
                        "lap": self.lap,
                        "travelled_m": round(self._travelled, 1),
                        "path_seen": round(self._seen_fraction, 3),
                    },
                )
            )
            self.lap += 1
            if not loop.closed or self.lap >= self.cfg.laps:
                self.completed_loops += 1
                self._next_loop(t, way_back=self._way_back_if_off_end(loop, eta))
                return np.zeros(4)
            self._begin_lap(t)
        if self.follower.lost:
            if not loop.closed:
                self.events.append(
                    ("loop_complete", {"loop": self.loop_index, "lap": self.lap, "edge_end": True})
                )
                self.completed_loops += 1
                self._next_loop(t, way_back=self._way_back_if_off_end(loop, eta))
                return np.zeros(4)
            # the recovery circle did not find the profile again: back to the loop's path
            self.events.append(("profile_lost", {"loop": self.loop_index}))
            self._begin_tracking(t, "profile_lost")
        front = est.get("front", UNDETECTED)
        right = est.get("right", UNDETECTED)
        w = self.depth_hold.step(loop.depth_m, float(eta[2]), dt)
        if not self._tracking and self._stalled(t):
            self._begin_tracking(t, "stalled", self.cfg.stall_path_m)
        if self._tracking and not self._path_found(t, front):
            if self._stalled(t):
                if self._detour_m >= self.mission.offset_m:
                    # held Ω farther out too: no way on along this loop; back the way it came
                    self.events.append(("loop_blocked", {"loop": self.loop_index, "lap": self.lap}))
                    self._next_loop(t, way_back=self._way_back(loop, eta, the_way_it_came=True))
                    return np.zeros(4)
                # held on the path too (rock the prior does not have): farther out
                self._detour_m = min(self._detour_m + self.cfg.stall_m, self.mission.offset_m)
                self.events.append(
                    ("path_detour", {"loop": self.loop_index, "offset_m": round(self._detour_m, 2)})
                )
            self.offset_m = self.follower.offset_m
            self.d_est_m = self.e_hf_m = self.slope_rad = _NAN
            return self._track_path(loop, eta, w)
        sp = self.follower.step(front, right, float(eta[3]), dt, t)
        self.events.extend(self.follower.events)
        self.follower.events.clear()
        if self.follower.mode == RECOVERY and self._path_recovery:
            # the profile is lost: the planned path, not the circle (control.horizontal.recovery)
            self._begin_tracking(t, "recovery")
            return self._track_path(loop, eta, w)
        self.behaviour = self.follower.mode
        self.offset_m = self.follower.offset_m
        if self.follower.mode == RECOVERY or not front.detected:
            self.d_est_m = self.e_hf_m = self.slope_rad = _NAN
        else:
            self.d_est_m = float(front.d)
            self.e_hf_m = self.follower.offset_m - float(front.d)
            self.slope_rad = math.atan(float(front.a))
        return self._merge(sp, Setpoint(w=w, source="depth"))

    def _loop_timeout(self, loop: Loop) -> float:
        laps = self.cfg.laps if loop.closed else 1
        planned = loop.length_m * laps / self.mission.control.horizontal.sway_speed_mps
        return self._timeout(self.cfg.loop_timeout_s, planned)

    def _way_back(self, loop: Loop, eta: np.ndarray, the_way_it_came: bool = False) -> np.ndarray:
        """Waypoints (k, 3) back to the end of an abandoned loop along its planned path.

        The next transit was planned from the loop's end; from anywhere else a straight
        line to it may cross the structure (a 3.8 km loop round an island, abandoned
        half-way). The path lies Ω off the prior and clear of its seabed, so the vehicle
        returns along it, the shorter way round for a closed loop, simplified to 1 m; or,
        ``the_way_it_came`` (a closed loop blocked ahead), backwards to its start, which is
        its end.
        """
        path = np.asarray(loop.path, dtype=float)
        i = int(np.argmin(np.hypot(path[:, 0] - eta[0], path[:, 1] - eta[1])))
        seg = np.hypot(*np.diff(path, axis=0).T)
        ahead = float(seg[i:].sum())
        backwards = the_way_it_came or float(seg[:i].sum()) < ahead
        back = path[i::-1] if loop.closed and backwards else path[i:]
        if len(back) > 2:
            back = np.asarray(shapely.simplify(shapely.LineString(back), 1.0).coords)
        return np.column_stack([back, np.full(len(back), loop.depth_m)])

    def _way_back_if_off_end(self, loop: Loop, eta: np.ndarray) -> np.ndarray | None:
        """:meth:`_way_back` for a finished loop that did not end within
        ``closure_radius_m`` of its planned end (closed by the whole path seen, following
        begun elsewhere than planned, an edge whose profile ended early), else None. Under a
        breakwater's overhang the straight line from there to the next start rose into rock
        (dev breakwater 9, Ω 3 m: closed 9.5 m from the loop's end)."""
        if self._at_end(loop, (float(eta[0]), float(eta[1]))):
            return None
        return self._way_back(loop, eta)

    def _next_loop(self, t: float, way_back: np.ndarray | None = None) -> None:
        nxt = self.loop_index + 1
        if nxt < len(self.plan.loops):
            self._begin_transit(nxt, t, way_back=way_back)
        else:
            self._set_state("surface", t)
            self.behaviour = "surface"
            self.loop_index = -1
            self._clear_following()
            # the ascent, like the next transit, was planned from the loop's end: an
            # abandoned last loop goes back there along its path first, a transit with the
            # transit's stall check and retrace
            self._wp = way_back if way_back is not None else np.empty((0, 3))
            self._wp_i = 0
            self._retracing = False
            self._transit_window.restart(t, (math.inf, 0))
            if len(self._wp):
                self.events.append(("way_back", {"waypoints": len(self._wp)}))

    def _way_back_to_end(self, t: float, eta: np.ndarray) -> np.ndarray | None:
        """The setpoint along the remaining way-back waypoints before the ascent, or None
        when they are done. Held on the way (less than ``stall_m`` closer to a waypoint in
        ``stall_s``), it retraces the vehicle's own track like a held transit, and held
        there too the mission is aborted (``transit_blocked``): a breakwater's blocked last
        loop was held on its way back by the prior's margin for 13 000 s, to the mission's
        timeout."""
        while self._wp_i < len(self._wp):
            if self._transit_stalled(t, eta) and not self._retrace(t, eta):
                return np.zeros(4)
            target = self._wp[self._wp_i]
            if np.linalg.norm(target - eta[:3]) > self.cfg.waypoint_tolerance_m:
                self.behaviour = "transit"
                return self._merge(self._goto(eta, target, self._speed, self._surface_heading))
            self._wp_i += 1
        return None

    def _step(self, t: float, dt: float, eta: np.ndarray, estimates: dict[str, Any]) -> np.ndarray:
        st = self.state
        p = (float(eta[0]), float(eta[1]), float(eta[2]))
        if not self._trail or math.dist(p, self._trail[-1]) >= TRAIL_STEP_M:
            self._trail.append(p)
        if st in ("dive", "transit"):
            return self._transit(t, dt, eta, estimates)
        if st == "approach":
            return self._approach(t, dt, eta, estimates)
        if st == "follow":
            return self._follow(t, dt, eta, estimates)
        if st == "surface":
            sp = self._way_back_to_end(t, eta)
            if sp is not None:
                return sp
        return self._surface(eta, dt, estimates)


class TransectExecutor(Executor):
    """Transect missions: dive, vertical following for ``length_m``, surface. See module doc."""

    plane = "vertical"

    def __init__(self, mission: Mission):
        super().__init__(mission)
        tr = mission.transect
        self.planned_loops = 1
        self.loop_index = -1
        self.heading_rad = math.radians(tr.heading_deg)
        self._surface_heading = self.heading_rad
        vc = mission.control.vertical
        self.follower = VerticalFollower(
            vc, mission.control.depth, self.heading_rad, mission.vehicle.max_heave_mps
        )
        self._start = np.array([tr.start_ne_m[0], tr.start_ne_m[1], tr.start_depth_m])
        self.cross_track = CrossTrackHold(
            vc.cross_track_kp,
            vc.cross_track_ki,
            vc.cross_track_max_mps,
            (tr.start_ne_m[0], tr.start_ne_m[1]),
            self.heading_rad,
        )
        self._loop_timeout_s = self._timeout(self.cfg.loop_timeout_s, self.planned_s)
        self._way_out = (float(tr.start_ne_m[0]), float(tr.start_ne_m[1]))
        self.events.append(("transit_start", {"loop": 0, "waypoints": 1}))

    def _step(self, t: float, dt: float, eta: np.ndarray, estimates: dict[str, Any]) -> np.ndarray:
        cfg = self.cfg
        if self.state == "dive":
            if np.linalg.norm(self._start - eta[:3]) <= cfg.waypoint_tolerance_m:
                self._set_state("follow", t, loop=0)
                self.loop_index = 0
                self._t_loop = t
                self._travelled = 0.0
                self._last = np.array(eta[:3], dtype=float)
                self.events.append(
                    ("loop_start", {"loop": 0, "depth_m": round(float(self._start[2]), 3)})
                )
            else:
                return self._merge(self._goto(eta, self._start, self._speed, self.heading_rad))
        if self.state == "follow":
            step = eta[:3] - self._last
            self._travelled += float(math.sqrt(step @ step))
            self._last = np.array(eta[:3], dtype=float)
            if self.cross_track.along(eta[0], eta[1]) >= self.mission.transect.length_m:
                detail = {"loop": 0, "lap": 0, "travelled_m": round(self._travelled, 1)}
                self.events.append(("loop_complete", detail))
                self.completed_loops = 1
                self._end_follow(t)
            elif t - self._t_loop > self._loop_timeout_s:
                self.events.append(("loop_timeout", {"loop": 0, "lap": 0}))
                self._end_follow(t)
            else:
                f = self.follower
                sp = f.step(estimates, float(eta[3]), float(eta[2]), dt, t)
                self.events.extend(f.events)
                f.events.clear()
                self.behaviour = f.behaviour
                # no δ is in force while the vehicle turns in place: the following plane
                # sweeps across the structure, its distances say nothing of the profile
                self.offset_m = _NAN if f.behaviour == "turn180" else f.offset_m
                if f.behaviour in ("bottom", "cliff", "ceiling"):
                    self.d_est_m = f.distance_m  # perpendicular to the fitted line
                    self.e_hf_m = f.error_m
                    self.slope_rad = f.slope
                else:
                    self.d_est_m = self.e_hf_m = self.slope_rad = _NAN
                v = self.cross_track.step(float(eta[0]), float(eta[1]), float(eta[3]), dt)
                return self._merge(Setpoint(v=v, source="cross_track"), sp)
        return self._surface(eta, dt, estimates)

    def _end_follow(self, t: float) -> None:
        self._set_state("surface", t)
        self.loop_index = -1
        self._surface_heading = self.follower.heading_ref
        self._clear_following()


def make_executor(mission: Mission) -> Executor:
    """The executor for the mission's ``type``."""
    if mission.type == "transect":
        return TransectExecutor(mission)
    return CoverageExecutor(mission)


def check_run_budget(m: Mission, duration_s: float | None, where: str) -> None:
    """Refuse a run whose simulated length (``duration_s`` if given, else the mission
    timeout: ``executor.mission_timeout_s`` or ``timeout_factor`` × the planned duration ×
    laps) takes more than :data:`MAX_SIMULATED_STEPS` steps of ``executor.dt_s``."""
    ex = m.executor
    limit = max(ex.mission_timeout_s, ex.timeout_factor * expected_duration(m))
    key = (
        "executor.laps"
        if limit > ex.mission_timeout_s and ex.laps > 1
        else ("executor.mission_timeout_s" if limit == ex.mission_timeout_s else "plan")
    )
    if duration_s is not None and duration_s < limit:
        limit, key = float(duration_s), "--duration-s"
    steps = limit / ex.dt_s
    if steps > MAX_SIMULATED_STEPS:
        if ex.dt_s < 0.01 and key != "--duration-s":
            key = "executor.dt_s"
        raise MissionError(
            f"the run could last {limit:.3g} simulated s, {steps:.3g} steps of executor.dt_s = "
            f"{ex.dt_s:g} s, more than {MAX_SIMULATED_STEPS:.0e}",
            where=key if key.startswith("--") else f"{where}{key}",
            hint="lower executor.laps or executor.mission_timeout_s, raise executor.dt_s, or "
            f"cap the run with --duration-s (at most {MAX_SIMULATED_STEPS * ex.dt_s:.3g} s)",
        )
