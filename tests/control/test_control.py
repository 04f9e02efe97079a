"""Control: PI, horizontal follower (§4.1), vertical follower (§4.2), setpoint merge."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from auvcover.control.config import DepthConfig, HorizontalConfig, VerticalConfig
from auvcover.control.hold import CrossTrackHold, DepthHold, goto_setpoint, heading_rate
from auvcover.control.horizontal import FOLLOW, RECOVERY, TURN90, HorizontalFollower
from auvcover.control.pi import PI, wrap_angle
from auvcover.control.setpoint import Setpoint, merge_setpoints
from auvcover.control.vertical import VerticalFollower, select_behaviour
from auvcover.testing import estimate as Est

NONE = Est(detected=False, d=float("nan"), a=float("nan"))


def test_pi_saturates_and_does_not_wind_up():
    pi = PI(kp=1.0, ki=0.5, limit=0.3)
    for _ in range(1000):  # 100 s of a large error
        out = pi.update(10.0, 0.1)
    assert out == pytest.approx(0.3)
    assert abs(pi.integral) <= 0.3 + 1e-12
    # without windup, a small opposite error brings the output out of saturation at once
    out = pi.update(-0.5, 0.1)
    assert out < 0.3 - 0.4


def test_pi_removes_steady_state_error_on_first_order_plant():
    pi = PI(kp=0.8, ki=0.3, limit=2.0)
    y, dt, disturbance = 0.0, 0.1, -0.2
    for _ in range(2000):
        u = pi.update(1.0 - y, dt)
        y += dt * (u + disturbance)
    assert y == pytest.approx(1.0, abs=1e-3)


def test_wrap_angle():
    assert wrap_angle(3 * math.pi) == pytest.approx(-math.pi)
    assert wrap_angle(-0.1) == pytest.approx(-0.1)
    assert wrap_angle(2 * math.pi + 0.2) == pytest.approx(0.2)


def test_merge_priority_and_limits():
    lim = (1.0, 0.5, 0.5, 0.5)
    out = merge_setpoints([Setpoint(u=2.0, r=-3.0), Setpoint(u=0.1, v=0.2, w=-0.7)], lim)
    np.testing.assert_allclose(out, [1.0, 0.2, -0.5, -0.5])
    np.testing.assert_allclose(merge_setpoints([Setpoint()], lim), [0, 0, 0, 0])


def test_follow_signs_and_sway_rule():
    cfg = HorizontalConfig(offset_m=5.0, sway_speed_mps=0.3)
    f = HorizontalFollower(cfg)
    sp = f.step(Est(a=0.0, d=5.2), NONE, 0.0, 0.1, 0.0)
    assert sp.u > 0 and abs(sp.r) < 1e-12 and sp.v == pytest.approx(0.3)
    assert f.e_hf == pytest.approx(-0.2)
    f.reset()
    sp = f.step(Est(a=0.0, d=4.0), NONE, 0.0, 0.1, 0.0)  # too close and out of tolerance
    assert sp.u < 0 and sp.v == 0.0
    f.reset()
    sp = f.step(Est(a=0.5, d=5.0), NONE, 0.0, 0.1, 0.0)  # wall recedes to starboard
    assert sp.r < 0 and sp.v == 0.0  # atan(0.5) = 26.6° > 10° tolerance
    f.reset()
    sp = f.step(Est(a=-0.1, d=5.0), NONE, 0.0, 0.1, 0.0)
    assert sp.r > 0 and sp.v == pytest.approx(0.3)  # 5.7° within tolerance


def _wall_estimate(pos, psi, wall_n):
    """Front estimate of an infinite wall ``north = wall_n`` seen from pose (pos, psi)."""
    # body x along heading; the wall x = a·y + b in body frame
    c, s = math.cos(psi), math.sin(psi)
    if c <= 0.1:
        return NONE
    dist_ahead = (wall_n - pos[0]) / c  # along the bow
    a = s / c  # x increases with y when the bow points east of north
    return Est(a=a, d=dist_ahead, detected=True)


def test_follow_converges_on_a_straight_wall():
    cfg = HorizontalConfig(offset_m=5.0)
    f = HorizontalFollower(cfg)
    pos = np.array([0.0, 0.0])
    psi = math.radians(20.0)
    dt = 0.1
    east0 = pos[1]
    for k in range(3000):
        sp = f.step(_wall_estimate(pos, psi, 7.0), NONE, psi, dt, k * dt)
        c, s = math.cos(psi), math.sin(psi)
        pos = pos + dt * np.array([c * sp.u - s * sp.v, s * sp.u + c * sp.v])
        psi = wrap_angle(psi + dt * sp.r)
    assert f.mode == FOLLOW
    assert abs(7.0 - pos[0] - 5.0) < 0.05  # true distance error
    assert abs(math.degrees(psi)) < 0.5
    assert pos[1] - east0 > 0.25 * 300 * 0.8  # advanced to starboard (east) most of the time


def test_turn90_on_right_detection():
    cfg = HorizontalConfig(offset_m=5.0, turn_rate_degps=15.0)
    f = HorizontalFollower(cfg)
    psi, dt = 0.0, 0.1
    sp = f.step(Est(d=5.0), Est(d=4.5), psi, dt, 0.0)
    assert f.mode == TURN90 and sp.r > 0 and sp.u == 0 and sp.v == 0
    assert f.events[-1][0] == "turn90"
    steps = 0
    while f.mode == TURN90 and steps < 200:
        psi = wrap_angle(psi + dt * sp.r)
        sp = f.step(Est(d=5.0), NONE, psi, dt, steps * dt)
        steps += 1
    assert f.mode == FOLLOW
    assert abs(math.degrees(psi) - 90.0) <= cfg.turn_tolerance_deg + 1.5
    assert 55 <= steps <= 65  # 90° at 15°/s = 6 s
    # a right profile farther than δh does not trigger
    f.reset()
    f.step(Est(d=5.0), Est(d=5.5), 0.0, dt, 0.0)
    assert f.mode == FOLLOW


def test_recovery_traces_circle_of_radius_offset():
    cfg = HorizontalConfig(offset_m=4.0, sway_speed_mps=0.3, recovery_min_sector_deg=30.0)
    f = HorizontalFollower(cfg)
    pos, psi, dt = np.array([0.0, 0.0]), 0.0, 0.05
    centre = np.array([4.0, 0.0])
    radii, misalign = [], []
    swept = 0.0
    for k in range(400):
        detected = swept > math.radians(10.0)  # reappears early: must be ignored until 30°
        front = (
            Est(d=4.0)
            if detected and swept > math.radians(35.0)
            else (Est(d=4.0) if detected else NONE)
        )
        sp = f.step(front, NONE, psi, dt, k * dt)
        if f.mode != RECOVERY:
            break
        c, s = math.cos(psi), math.sin(psi)
        pos = pos + dt * np.array([c * sp.u - s * sp.v, s * sp.u + c * sp.v])
        psi = wrap_angle(psi + dt * sp.r)
        swept += abs(dt * sp.r)
        rel = centre - pos
        radii.append(np.linalg.norm(rel))
        misalign.append(abs(wrap_angle(math.atan2(rel[1], rel[0]) - psi)))
    assert f.mode == FOLLOW
    assert math.degrees(swept) >= 30.0
    assert max(abs(np.array(radii) - 4.0)) < 0.02
    assert math.degrees(max(misalign)) < 0.5
    # counter-clockwise seen from above: heading decreased (wraps the convex corner)
    assert psi < 0
    kinds = [k for k, _ in f.events]
    assert kinds == ["recovery_start", "recovery_end"]


def test_recovery_safety_exits_before_the_minimum_sector():
    """A wall to starboard closer than δh ends the circle with the 90° turn; a frontal
    profile closer than δh − tolerance ends it with following (both before the 30° sector
    during which estimates are otherwise ignored)."""
    cfg = HorizontalConfig(offset_m=4.0, distance_tolerance_m=0.5, recovery_min_sector_deg=30.0)
    for ests, mode in (
        ((NONE, Est(d=3.0)), TURN90),  # a wall 3 m to starboard
        ((Est(d=3.2), NONE), FOLLOW),  # a frontal wall 3.2 m ahead (< 4 − 0.5)
        ((Est(d=3.8), NONE), RECOVERY),  # 3.8 m ahead: within tolerance, ignored until 30°
    ):
        f = HorizontalFollower(cfg)
        f.step(NONE, NONE, 0.0, 0.1, 0.0)  # lost: recovery starts
        assert f.mode == RECOVERY
        f.step(*ests, 0.01, 0.1, 0.1)  # 0.6° of arc swept
        assert f.mode == mode, (ests, f.mode)


def test_recovery_gives_up_after_max_sector():
    cfg = HorizontalConfig(offset_m=2.0, recovery_max_sector_deg=90.0)
    f = HorizontalFollower(cfg)
    psi, dt = 0.0, 0.1
    for k in range(2000):
        sp = f.step(NONE, NONE, psi, dt, k * dt)
        psi = wrap_angle(psi + dt * sp.r)
        if f.lost:
            break
    assert f.lost and f.mode == RECOVERY
    assert [k for k, _ in f.events][-1] == "profile_lost"


def test_depth_hold_and_goto():
    dh = DepthHold(DepthConfig(), max_heave_mps=0.5)
    assert dh.step(10.0, 2.0, 0.1) == pytest.approx(0.5)
    assert dh.step(10.0, 10.5, 0.1) < 0
    assert heading_rate(math.radians(10), 0.0, 0.8, 1.0) == pytest.approx(0.8 * math.radians(10))
    sp = goto_setpoint(
        (0.0, 0.0, 0.0, math.pi / 2), (10.0, 0.0, 0.0), 0.5, math.pi / 2, 0.8, 0.3, 2.0
    )
    # facing east, target north → move to port (negative sway), no surge
    assert sp.u == pytest.approx(0.0, abs=1e-9) and sp.v == pytest.approx(-0.5)
    sp = goto_setpoint((0.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.5, 0.0, 0.8, 0.3, 2.0)
    assert sp.u == pytest.approx(0.25)  # slowed within 2 m


def test_multiplexer_rules():
    ests = {"bottom": Est(d=2, t_newest=10.0), "cliff": Est(d=3, t_newest=9.0), "ceiling": NONE}
    assert select_behaviour(ests, {"bottom": 5.0, "cliff": 8.0}, "onset") == "cliff"
    assert select_behaviour(ests, {"bottom": 5.0, "cliff": 8.0}, "newest") == "bottom"
    assert select_behaviour(ests, {}, "nearest") == "bottom"
    assert select_behaviour(ests, {}, "nearest", current="cliff", hysteresis_m=1.5) == "cliff"
    assert select_behaviour(ests, {}, "nearest", current="cliff", hysteresis_m=0.5) == "bottom"
    steep = {"bottom": Est(d=2, a=5.0), "cliff": Est(d=3)}
    assert select_behaviour(steep, {}, "nearest", max_slope=1.0) == "cliff"
    assert (
        select_behaviour({"bottom": NONE, "cliff": NONE, "ceiling": NONE}, {}, "onset") == "search"
    )


def test_multiplexer_refuses_the_followed_profile_seen_edge_on():
    # bottom followed too close: the top enters the cliff region, cells 1.0–1.5 m below the
    # vehicle (fit x = a·z + b evaluated at the nearest end z = 1.0: d̂ = b + a)
    edge = Est(d=2.6, a=-4.0, b=6.6)
    ests = {"bottom": Est(d=1.4), "cliff": edge}
    kw = {"current": "bottom", "ahead_m": 3.0, "max_slope": 1.2, "hysteresis_m": 0.3}
    assert select_behaviour(ests, {}, "nearest", edge_on_level_m=0.7, **kw) == "bottom"
    assert select_behaviour(ests, {}, "nearest", edge_on_level_m=1.1, **kw) == "cliff"
    # a step's face ahead spans the vehicle's level (d̂ = b): hand-over
    step = {"bottom": Est(d=2.0), "cliff": Est(d=2.9, a=-3.0, b=2.9)}
    assert select_behaviour(step, {}, "nearest", edge_on_level_m=0.7, **kw) == "cliff"
    # under a ceiling the same rule, mirrored: cells above the vehicle
    kw["current"] = "ceiling"
    ceil = {"ceiling": Est(d=1.5), "cliff": Est(d=1.3, a=1.1, b=2.5)}  # nearest end z = −1.09
    assert select_behaviour(ceil, {}, "nearest", edge_on_level_m=0.7, **kw) == "ceiling"
    ceil["cliff"] = Est(d=1.3, a=-1.1, b=2.5)  # cells below the vehicle: a wall's foot
    assert select_behaviour(ceil, {}, "nearest", edge_on_level_m=0.7, **kw) == "cliff"


def test_multiplexer_refuses_the_followed_profile_receding_ahead():
    # the pool's south ramp descending ahead of the bottom follower: the beam cone puts cells
    # above the ramp up to the vehicle's level (span end z 0.3 m below); the fit recedes
    # below at 56° from the vertical (a = 1.5 > tan 50° = 1.19): the ramp going on downhill
    kw = {"current": "bottom", "ahead_m": 3.0, "max_slope": math.tan(math.radians(50.0))}
    down = {"bottom": Est(d=3.0), "cliff": Est(d=1.8, a=1.5, b=1.35)}
    assert select_behaviour(down, {}, "nearest", edge_on_level_m=0.7, **kw) == "bottom"
    # the same fit rising ahead (a < 0: a cliff's foot mixed with the floor) is handed over,
    # whatever its slope, as is a wall leaning away below less than 50° from the vertical
    up = {"bottom": Est(d=3.0), "cliff": Est(d=1.8, a=-1.5, b=2.25)}
    assert select_behaviour(up, {}, "nearest", edge_on_level_m=0.7, **kw) == "cliff"
    lean = {"bottom": Est(d=3.0), "cliff": Est(d=1.8, a=1.1, b=1.47)}
    assert select_behaviour(lean, {}, "nearest", edge_on_level_m=0.7, **kw) == "cliff"
    # mirrored under a ceiling: a fit rising ahead (a < −tan 50°) is the ceiling going on
    kw["current"] = "ceiling"
    rise = {"ceiling": Est(d=1.5), "cliff": Est(d=1.3, a=-1.5, b=0.85)}
    assert select_behaviour(rise, {}, "nearest", edge_on_level_m=0.7, **kw) == "ceiling"


def test_ceiling_lip_rise_then_cliff_then_top():
    v = _vert(turn_rate_degps=90.0, lip_clear_m=0.5, lip_backoff_mps=0.15)
    psi, dt, t, depth = 0.0, 0.1, 0.0, 14.0
    v.step({"cliff": Est(d=2.0)}, psi, depth, dt, t)

    def fly(ests, n=100):
        nonlocal psi, t
        for _ in range(n):
            t += dt
            sp = v.step(ests, psi, depth, dt, t)
            psi = wrap_angle(psi + dt * sp.r)
        return sp

    fly({"ceiling": Est(d=2.0)}, 60)  # turn (2 s), then follow the ceiling at 12 m
    fly({"ceiling": Est(d=1.7)}, 40)  # its last d̂ mixes the lip's edge: reads short
    assert v.behaviour == "ceiling" and v.flipped
    # the ceiling ends (its region now sees the lip's face steep); the floor 4 m below
    lip_view = {"ceiling": Est(d=1.8, a=3.0), "bottom": Est(d=4.0)}
    fly(lip_view, 40)
    # the lip's depth is the shallowest ceiling depth followed (14 − 2), not the last (12.3)
    assert not v.flipped and v.lip_depth == pytest.approx(12.0) and v.lip_rising
    sp = fly({**lip_view, "ceiling": Est(d=1.2), "cliff": Est(d=3.5, a=0.5)}, 1)
    # below the ceiling's depth: rise backing away; neither ceiling, bottom nor cliff engage
    assert v.behaviour == "lip" and sp.w == pytest.approx(-0.3) and sp.u == pytest.approx(-0.15)
    depth = 11.4  # risen more than 0.5 m above the ceiling: the face above the lip is followed
    # (the lower end of the face reaches into the front of the bottom region, at the ceiling's
    # depth, 11.4 + 0.7 m: no bottom, the top lies above it)
    sp = fly({"ceiling": Est(d=1.0), "cliff": Est(d=2.0), "bottom": Est(d=0.7)}, 1)
    assert v.behaviour == "cliff" and not v.lip_rising and sp.w < 0 and not v.flipped
    # the ceiling region (the lip's underside from outside) is ignored until on the top
    fly({"ceiling": Est(d=1.0), "cliff": Est(d=2.0)}, 5)
    assert v.behaviour == "cliff" and not v.flipped
    assert v.lip_depth == pytest.approx(12.0)
    depth = 8.0
    fly({"bottom": Est(d=2.0)}, 2)
    assert v.behaviour == "bottom" and v.lip_depth is None
    kinds = [k for k, _ in v.events]
    assert kinds.count("ceiling_turn") == 2 and "lip" in kinds and kinds[-1] == "lip_end"


def test_ceiling_left_after_a_short_follow_is_no_lip():
    """A ceiling dropped within ``lip_min_follow_s`` of being followed (a misdetection in a
    corner) reverts the turn without rising round a lip."""
    v = _vert(turn_rate_degps=90.0, lip_min_follow_s=5.0)
    psi, t = 0.0, 0.0
    v.step({"cliff": Est(d=2.0)}, psi, 14.0, 0.1, t)
    for ests, n in (({"ceiling": Est(d=2.0)}, 40), ({"bottom": Est(d=3.0)}, 1)):
        for _ in range(n):
            t += 0.1
            sp = v.step(ests, psi, 14.0, 0.1, t)
            psi = wrap_angle(psi + 0.1 * sp.r)
    kinds = [k for k, _ in v.events]
    assert kinds.count("ceiling_turn") == 2 and "lip" not in kinds
    assert v.lip_depth is None and not v.flipped and v.behaviour == "turn180"


def _vert(**kw):
    return VerticalFollower(VerticalConfig(offset_m=2.0, **kw), DepthConfig(), 0.0, 0.5)


def _crest(v, depth=16.4, rise=0.6):
    """Climb a step's face by ``rise``, then lose it over its top: its cells end 1.2 m below
    the vehicle ((d̂ − b)/a = 1.2: the top at 17.6 m); the bottom region still sees the level
    below, 3.4 m down."""
    cliff = Est(d=1.9, a=0.4, b=1.42)
    v.step({"cliff": cliff, "bottom": Est(d=3.4)}, 0.0, depth + rise, 0.1, 0.0)
    v.step({"cliff": cliff, "bottom": Est(d=3.4)}, 0.0, depth, 0.1, 0.05)
    assert v.behaviour == "cliff"
    return v.step({"bottom": Est(d=3.4)}, 0.0, depth, 0.1, 0.1)


def test_cliff_climbed_over_its_top_holds_depth_onto_it():
    v = _vert(crest_timeout_s=20.0)
    sp = _crest(v)
    # not back down to the foot of the step: advance at the depth reached (search)
    assert v.behaviour == "search" and sp.u == pytest.approx(0.3) and sp.w == pytest.approx(0.0)
    assert [k for k, _ in v.events][-2:] == ["crest", "behaviour"]
    # the bottom region mixes the level below with the top's edge (2.7 m, steep fit): followed,
    # but the vehicle does not descend, even when that mix reads about δv
    for t, d, a in ((0.2, 2.7, -0.7), (0.3, 2.1, 0.0)):
        sp = v.step({"bottom": Est(d=d, a=a)}, 0.0, 16.4, 0.1, t)
        assert v.behaviour == "bottom" and sp.u > 0.0 and sp.w <= 0.0
    # the bottom region reads the top (17.8 m, within mux_hysteresis_m of 17.6 m): the crest
    # is over, the bottom PI descends again
    v.step({"bottom": Est(d=1.4)}, 0.0, 16.4, 0.1, 0.35)
    assert v.behaviour == "bottom"
    sp = v.step({"bottom": Est(d=2.7)}, 0.0, 16.4, 0.1, 0.4)
    assert v.behaviour == "bottom" and sp.w > 0.0


def test_crest_times_out_and_can_be_disabled():
    v = _vert(crest_timeout_s=2.0)
    _crest(v)
    t = 0.1
    for _ in range(19):  # 2 s holding depth over nothing closer than the level below
        t += 0.1
        v.step({"bottom": Est(d=3.4)}, 0.0, 16.4, 0.1, t)
        assert v.behaviour == "search"
    sp = v.step({"bottom": Est(d=3.4)}, 0.0, 16.4, 0.1, t + 0.2)
    assert v.behaviour == "bottom" and sp.w > 0.0  # a thin wall: down to the far level
    v = _vert(crest_timeout_s=0.0)  # disabled: the bottom takes over at once and descends
    sp = _crest(v)
    assert v.behaviour == "bottom" and sp.w > 0.0
    assert "crest" not in [k for k, _ in v.events]
    # a wall (vertical fit) that is lost is no crest
    v = _vert(crest_timeout_s=20.0)
    v.step({"cliff": Est(d=1.9, a=0.0, b=1.9), "bottom": Est(d=3.4)}, 0.0, 17.0, 0.1, 0.0)
    v.step({"bottom": Est(d=3.4)}, 0.0, 16.4, 0.1, 0.1)
    assert v.behaviour == "bottom" and "crest" not in [k for k, _ in v.events]
    # nor is a cliff lost before the vehicle has risen crest_min_rise_m on it (far or mixed
    # cells, a pool's opposite ramp)
    v = _vert(crest_timeout_s=20.0, crest_min_rise_m=0.3)
    sp = _crest(v, rise=0.1)
    assert v.behaviour == "bottom" and sp.w > 0.0 and "crest" not in [k for k, _ in v.events]


def test_vertical_bottom_cliff_signs():
    v = _vert()
    sp = v.step({"bottom": Est(d=2.5, a=0.0, t_newest=1.0)}, 0.0, 10.0, 0.1, 1.0)
    assert v.behaviour == "bottom" and sp.w > 0 and sp.u > 0  # too high → descend, advance
    # a cliff beyond δv + handover_m (3 m), about as near as the bottom: hysteresis keeps bottom
    v.step({"bottom": Est(d=3.1), "cliff": Est(d=3.2, t_newest=1.1)}, 0.0, 10.0, 0.1, 1.1)
    assert v.behaviour == "bottom"
    # within 3 m the cliff ahead takes over although the bottom is nearer (hand-over)
    v.step({"bottom": Est(d=2.0), "cliff": Est(d=2.9, t_newest=1.1)}, 0.0, 10.0, 0.1, 1.1)
    assert v.behaviour == "cliff"
    sp = v.step(
        {"bottom": Est(d=2.0), "cliff": Est(d=1.6, a=0.0, t_newest=1.1)}, 0.0, 10.0, 0.1, 1.1
    )
    assert v.behaviour == "cliff" and sp.w < 0  # climb
    assert sp.u < 0  # 1.6 m < δv: also backs off
    sp = v.step({"cliff": Est(d=2.0, a=0.0)}, 0.0, 10.0, 0.1, 1.2)
    assert abs(sp.u) < 0.01 and sp.w == pytest.approx(-0.3)  # on distance: climbs at V
    # engaged, a steep fit (a step's top edge-on) keeps the cliff: climb, never advance
    sp = v.step({"bottom": Est(d=1.9), "cliff": Est(d=2.8, a=3.0)}, 0.0, 10.0, 0.1, 1.3)
    assert v.behaviour == "cliff" and sp.u == pytest.approx(0.0) and sp.w < -0.05
    # not engaged and beyond the hand-over distance, a steep fit is no candidate
    v2 = _vert()
    v2.step({"cliff": Est(d=3.5, a=3.0)}, 0.0, 10.0, 0.1, 0.0)
    assert v2.behaviour == "search"


def test_vertical_keeps_the_perpendicular_distance_on_a_slope():
    """On a 45° bottom (a = −1: rising ahead) d̂ along z = 2√2 m is δv = 2 m from the line:
    no heave correction, the advance at V along the tangent; the distance logged is 2 m."""
    v = _vert(z_ki=0.0)
    sp = v.step({"bottom": Est(d=2.0 * math.sqrt(2.0), a=-1.0)}, 0.0, 10.0, 0.1, 1.0)
    assert v.behaviour == "bottom"
    assert v.distance_m == pytest.approx(2.0) and v.error_m == pytest.approx(0.0, abs=1e-12)
    assert sp.u == pytest.approx(0.3 / math.sqrt(2.0)) and sp.w == pytest.approx(sp.u * -1.0)
    # the same d̂ on a flat bottom is 0.83 m too far: descend
    sp = v.step({"bottom": Est(d=2.0 * math.sqrt(2.0), a=0.0)}, 0.0, 10.0, 0.1, 1.1)
    assert v.distance_m == pytest.approx(2.83, abs=0.01) and sp.w > 0.2


def test_cliff_hands_over_to_the_ceiling_it_climbs_into():
    v = _vert()
    v.step({"cliff": Est(d=2.0)}, 0.0, 10.0, 0.1, 0.0)
    assert v.behaviour == "cliff"
    # the ceiling is farther than the cliff but within δv + 1 m: the climb hands over
    sp = v.step({"cliff": Est(d=2.0), "ceiling": Est(d=2.8)}, 0.0, 10.0, 0.1, 0.1)
    assert v.behaviour == "turn180" and v.flipped
    assert abs(sp.r) == pytest.approx(math.radians(15.0)) and sp.u == 0.0  # stop and turn
    assert (
        select_behaviour(
            {"cliff": Est(d=2.0), "ceiling": Est(d=3.5)},
            {},
            "nearest",
            current="cliff",
            ahead_m=3.0,
        )
        == "cliff"
    )


def test_no_ceiling_turn_while_cresting_a_cliff():
    """A cliff whose cells end below the vehicle (a step's top passing under it) runs into no
    ceiling: a ceiling fit seen then (cone returns at the edge) engages no 180° turn. The same
    ceiling over a wall that spans the vehicle's level does."""
    v = _vert()
    top_below = Est(d=2.0, a=-2.4, b=4.3)  # (d̂ − b)/a = 0.96 m: the cells end below
    v.step({"cliff": top_below}, 0.0, 16.5, 0.1, 0.0)
    v.step({"cliff": top_below, "ceiling": Est(d=2.7, a=-1.1)}, 0.0, 16.5, 0.1, 0.1)
    assert v.behaviour == "cliff" and not v.flipped
    v = _vert()
    wall = Est(d=2.0, a=0.0, b=2.0)
    v.step({"cliff": wall}, 0.0, 16.5, 0.1, 0.0)
    v.step({"cliff": wall, "ceiling": Est(d=2.7, a=-1.1)}, 0.0, 16.5, 0.1, 0.1)
    assert v.behaviour == "turn180" and v.flipped


def test_ceiling_turn_engages_and_reverts():
    v = _vert(turn_rate_degps=30.0)
    psi, dt, t = 0.0, 0.1, 0.0
    v.step({"cliff": Est(d=2.0)}, psi, 10.0, dt, t)
    ests = {"cliff": Est(d=2.0), "ceiling": Est(d=1.5)}
    turned = 0
    for _ in range(200):
        t += dt
        sp = v.step(ests, psi, 10.0, dt, t)
        psi = wrap_angle(psi + dt * sp.r)
        if v.behaviour == "turn180":
            turned += 1
        if v.behaviour == "ceiling":
            break
    assert v.flipped and v.behaviour == "ceiling"
    assert abs(abs(math.degrees(psi)) - 180.0) < 4.0
    assert 55 <= turned <= 65  # 180° at 30°/s
    sp = v.step({"ceiling": Est(d=2.4)}, psi, 10.0, dt, t + dt)
    assert sp.u > 0 and sp.w < 0  # forward, rising towards the ceiling
    # the ceiling vanishes → revert the turn to the transect heading
    for _ in range(200):
        t += dt
        sp = v.step({"bottom": Est(d=2.0)}, psi, 10.0, dt, t)
        psi = wrap_angle(psi + dt * sp.r)
        if not v.turning:
            break
    assert not v.flipped and abs(math.degrees(psi)) < 4.0
    kinds = [k for k, _ in v.events]
    assert kinds.count("ceiling_turn") == 2


def test_cross_track_hold_sign_and_flipped_heading():
    xt = CrossTrackHold(0.3, 0.0, 0.2, (0.0, 0.0), 0.0)  # a line due north through 0
    assert xt.error(5.0, 1.0) == pytest.approx(1.0)  # 1 m east = to starboard of the line
    assert xt.step(5.0, 1.0, 0.0, 0.1) == pytest.approx(-0.2)  # saturated, back to port
    # turned 180° (under a ceiling) the body's starboard points west: sway to starboard
    assert xt.step(5.0, 0.5, math.pi, 0.1) == pytest.approx(0.15)
    # a line heading east: north of it is port of the line
    east = CrossTrackHold(0.3, 0.0, 0.2, (0.0, 0.0), 0.5 * math.pi)
    assert east.error(1.0, 7.0) == pytest.approx(-1.0)


def test_surge_holds_a_protrusion_clear_of_the_face_at_the_offset():
    """The line fit over a face reads 5 m at δh = 5 m. Nearest evidence within the
    tolerance (0.5 m) of the fit is the face's roughness: nothing changes. Evidence standing
    clear of the face by two tolerances or more (a pile in front of a far wall) is held at
    δh itself; in between e_hf is blended linearly, continuous at both ends, and never
    regulates the evidence closer than the old rule (δh − the tolerance)."""
    cfg = HorizontalConfig(offset_m=5.0)
    plain = HorizontalFollower(cfg).regulate(Est(d=5.0), 0.1)
    assert plain[0] == pytest.approx(0.0) and plain[2]
    assert HorizontalFollower(cfg).regulate(Est(d=5.0, d_near=4.6), 0.1) == plain

    def e_hf(d_near: float, d: float = 5.0) -> float:
        f = HorizontalFollower(cfg)
        f.regulate(Est(d=d, d_near=d_near), 0.1)
        return f.e_hf

    # a pile at 3.5 m before a face at 5 m: regulated on 3.5 m, 1.5 m too close
    assert e_hf(3.5) == pytest.approx(1.5)
    # a pile at 5 m before a far wall at 9 m: held where it is, at δh
    assert e_hf(5.0, d=9.0) == pytest.approx(0.0)
    # the blend: gap 0.75 m (halfway between 0.5 and 1.0) regulates on 5 − 0.5 = 4.5 m
    assert e_hf(4.25) == pytest.approx(0.5)
    # continuous at gap = tol and at gap = 2·tol
    assert e_hf(4.5 - 1e-9) == pytest.approx(0.0, abs=1e-6)
    assert e_hf(4.0 + 1e-9) == pytest.approx(1.0, abs=1e-6)
    # never nearer than the evidence + the tolerance (the old rule): e_hf ≥ δh − d_near − tol
    for d_near in np.linspace(0.5, 5.0, 46):
        assert e_hf(float(d_near)) >= 5.0 - d_near - 0.5 - 1e-9
    f = HorizontalFollower(cfg)
    u, _, ok = f.regulate(Est(d=5.0, d_near=3.9), 0.1)
    # gap 1.1 m ≥ 2·tol: regulated on 3.9 m, 1.1 m too close, surge back at the PI's
    # saturation, no sway
    assert f.e_hf == pytest.approx(1.1)
    assert u == pytest.approx(-cfg.surge_max_mps)
    assert not ok


def test_a_profile_to_follow_must_span_half_the_front_region():
    """A front detection over 0.2 of the region (0.6 m of a 3 m region: a pile) at δh is no
    profile to follow: the follower recovers; over 0.6 of it, it follows; with
    wall_min_span = 0 (the paper's rule) the pile is followed."""
    cfg = HorizontalConfig(offset_m=5.0)
    f = HorizontalFollower(cfg)
    f.step(Est(d=5.0, span=0.2), NONE, 0.0, 0.1, 0.0)
    assert f.mode == RECOVERY
    assert f.events[-1] == ("recovery_start", {"reason": "not_frontal"})
    g = HorizontalFollower(cfg)
    g.step(Est(d=5.0, span=0.6), NONE, 0.0, 0.1, 0.0)
    assert g.mode == FOLLOW
    h = HorizontalFollower(replace(cfg, wall_min_span=0.0))
    h.step(Est(d=5.0, span=0.2), NONE, 0.0, 0.1, 0.0)
    assert h.mode == FOLLOW
