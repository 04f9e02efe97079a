"""Real priors from ../shared/data: the CIRS pool and the Medes Islands (paper §7)."""

from __future__ import annotations

import numpy as np
import pytest

from auvcover.bathymetry import load
from auvcover.planning import PlanParams, plan
from auvcover.planning.transits import make_clearance, seabed_fraction

from .helpers import signed_area_ne


def test_cirs_pool_at_4m_one_clockwise_loop(cirs_tank_obj):
    b = load(cirs_tank_obj, file_frame="ned")
    # the 5 m floor is 1 m under the level: the tank's seabed clearance (its margin 0.25 m)
    p = plan(b, PlanParams(levels_m=(4.0,), offset_m=1.5, seabed_clearance_m=1.0))
    assert len(p.loops) == 1
    lp = p.loops[0]
    lo, hi = lp.contour.min(axis=0), lp.contour.max(axis=0)
    assert lo == pytest.approx([-2.9, -4.0], abs=0.15)
    assert hi == pytest.approx([2.9, 4.0], abs=0.15)
    assert lp.closed and lp.contour_closed
    # inward by Ω and clockwise on a map (walls on the left, seen from inside)
    assert lp.path.min(axis=0) == pytest.approx(lo + 1.5, abs=0.05)
    assert lp.path.max(axis=0) == pytest.approx(hi - 1.5, abs=0.05)
    assert signed_area_ne(lp.path) > 0
    # the dive from the default launch (over the 5 m flat) is a clear straight line
    assert p.transits[0].resolution == "direct"
    assert p.transits[0].waypoints[0, 2] == 0.0 and p.transits[0].waypoints[-1, 2] == 4.0
    assert p.dropped == () and p.warnings == ()


def test_medes_keeps_only_paths_clear_of_the_seabed(medes_asc):
    """Medes' flanks are gentle: at Ω = 5 m many paths run within the 1 m seabed clearance
    (the seabed Ω beyond a contour is barely deeper than the level). They are dropped with the
    reason; what is kept is clear of the seabed over at least 95% of its length."""
    b = load(medes_asc)
    p = plan(b, PlanParams(offset_m=5.0))
    assert p.delta_lambda_m == pytest.approx(5.7735, abs=1e-4)
    # five levels by Δλ; the three shallowest have no path clear of the seabed
    assert p.levels_m == pytest.approx((26.20, 20.43), abs=0.01)
    for d in ("14.65", "8.88", "3.11"):
        assert f"level {d} m: no followable path at Ω = 5 m" in p.dropped
    seabed_drops = [d for d in p.dropped if "of the seabed over" in d]
    assert len(seabed_drops) >= 10
    model = make_clearance(b, p.params.seabed_clearance_m, p.params.transit_step_m)
    for lp in p.loops:
        frac = seabed_fraction(model, lp.path, lp.depth_m, p.params.transit_step_m)
        assert frac <= 0.05
    # what remains is the steep islet to the north: one closed loop per level
    assert [lp.closed for lp in p.loops] == [True, True]
    assert all(np.hypot(*(lp.start - [1740.0, 1000.0])) < 30.0 for lp in p.loops)
    # every transit resolved, none kept straight through rock
    assert not [w for w in p.warnings if "kept straight" in w]
    assert {t.resolution for t in p.transits} <= {"direct", "over", "around"}
    assert p.total_path_m == pytest.approx(
        sum(lp.length_m for lp in p.loops) + sum(t.length_m for t in p.transits)
    )
    assert np.isfinite(p.estimated_duration_s) and p.estimated_duration_s > p.total_path_m


def test_medes_at_omega_20_two_closed_loops(medes_asc):
    """Ω = 20 m: one level (11.77 m); the two open west-coast paths lie on the seabed (100%
    and 54% of them within 1 m) and are dropped; the main island and the islet remain."""
    b = load(medes_asc)
    p = plan(b, PlanParams(offset_m=20.0))
    assert p.levels_m == (pytest.approx(11.767, abs=1e-3),)
    assert [lp.closed for lp in p.loops] == [True, True]
    assert [round(lp.length_m) for lp in p.loops] == [3847, 251]
    assert sum("of the seabed over" in d for d in p.dropped) == 2
