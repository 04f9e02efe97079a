"""Real priors from ../shared/data: the CIRS pool and the Medes Islands (paper §7)."""

from __future__ import annotations

import numpy as np
import pytest

from auvcover.bathymetry import load
from auvcover.planning import PlanParams, plan

from .helpers import signed_area_ne


def test_cirs_pool_at_4m_one_clockwise_loop(cirs_tank_obj):
    b = load(cirs_tank_obj, file_frame="ned")
    p = plan(b, PlanParams(levels_m=(4.0,), offset_m=1.5))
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


def test_medes_closed_loops_shallow_open_edges_deep(medes_asc):
    b = load(medes_asc)
    p = plan(b, PlanParams(offset_m=5.0))
    assert p.delta_lambda_m == pytest.approx(5.7735, abs=1e-4)
    assert len(p.levels_m) == 5
    counts = dict(zip(p.levels_m, p.edge_counts, strict=True))
    shallow, deep = min(p.levels_m), max(p.levels_m)
    # several closed loops near the surface (around islets; their edges touch the land
    # no-data, so they count as open edges), open edges running off the grid deeper
    assert sum(counts[shallow]) >= 10
    assert counts[deep][1] >= 1 and counts[deep][0] <= 1
    closed_shallow = [lp for lp in p.loops if lp.depth_m == shallow and lp.closed]
    assert len(closed_shallow) >= 5
    assert any(not lp.closed for lp in p.loops if lp.depth_m == deep)
    # every transit was resolved, none left blocked
    assert not [w for w in p.warnings if "not clear" in w]
    assert {t.resolution for t in p.transits} <= {"direct", "over", "around"}
    assert p.total_path_m == pytest.approx(
        sum(lp.length_m for lp in p.loops) + sum(t.length_m for t in p.transits)
    )
    assert np.isfinite(p.estimated_duration_s) and p.estimated_duration_s > p.total_path_m
