"""Analytic shapes: circles on a cone, a saddle, a basin, a grid cut by its boundary."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcover.errors import PlanningError
from auvcover.planning import PlanParams, plan
from auvcover.planning.core import cone_bias, cone_bias_warnings
from auvcover.planning.slicing import GridSlicer

from .helpers import cone, grid, signed_area_ne


@pytest.mark.parametrize("level", [31.0, 33.0, 36.0])
def test_cone_contour_and_path_are_circles(level):
    b = cone(cell_m=0.5)
    p = plan(b, PlanParams(levels_m=(level,), offset_m=5.0))
    assert len(p.loops) == 1
    lp = p.loops[0]
    r = (level - 28.0) / (12.0 / 45.0)
    rc = np.hypot(*lp.contour.T)
    rp = np.hypot(*lp.path.T)
    # marching squares on a 0.5 m grid: the contour is within a few cm of the circle
    assert rc.min() == pytest.approx(r, abs=0.05) and rc.max() == pytest.approx(r, abs=0.05)
    assert rp.min() == pytest.approx(r + 5.0, abs=0.05)
    assert rp.max() == pytest.approx(r + 5.0, abs=0.05)
    assert lp.closed and lp.contour_closed
    assert lp.length_m == pytest.approx(2 * np.pi * (r + 5.0), rel=0.005)
    # counter-clockwise around the island on a map: negative area in (north, east)
    assert signed_area_ne(lp.path) == pytest.approx(-np.pi * (r + 5.0) ** 2, rel=0.01)
    # the path is re-rolled to start (and end) at its start point
    assert np.allclose(lp.path[0], lp.start) and np.allclose(lp.path[-1], lp.start)


def test_start_heading_faces_the_structure():
    p = plan(cone(), PlanParams(levels_m=(33.0,), launch_ne_m=(0.0, -55.0)))
    lp = p.loops[0]
    # the start is the path point closest to the launch point, due west of the summit
    assert lp.start[0] == pytest.approx(0.0, abs=0.3)
    assert lp.start[1] == pytest.approx(-(5.0 / (12.0 / 45.0) + 5.0), abs=0.1)
    # facing the summit = facing east = 90°
    assert np.degrees(lp.start_heading_rad) == pytest.approx(90.0, abs=2.0)
    # counter-clockwise seen from above on the west side = heading south (track)
    d = lp.path[1] - lp.path[0]
    assert d[0] < 0 and abs(d[1]) < abs(d[0])


def test_two_peaks_saddle():
    # two cones 30 m apart, merged below the saddle at ~34 m
    def depth(N, E):
        r1 = np.hypot(N, E + 15.0)
        r2 = np.hypot(N, E - 15.0)
        return np.minimum(np.minimum(28.0 + 0.4 * r1, 28.0 + 0.4 * r2), 40.0)

    b = grid(depth, half_m=50.0, cell_m=0.5)
    sl = GridSlicer(b.north, b.east, b.depth)
    above, below = sl.edges(32.0), sl.edges(36.0)
    assert [e.closed for e in above] == [True, True]
    assert [e.closed for e in below] == [True]
    # with Ω = 1 m the offsets stay apart above the saddle (gap 2·(15 − 10) = 10 m > 2Ω);
    # topology only: on these 22° flanks a path 1 m out is 0.4 m above the seabed
    p = plan(b, PlanParams(levels_m=(36.0, 32.0), offset_m=1.0, seabed_clearance_m=0.0))
    per_level = [sum(lp.depth_m == d for lp in p.loops) for d in (36.0, 32.0)]
    assert per_level == [1, 2]
    assert p.edge_counts == ((1, 0), (2, 0))
    # with Ω = 6 m they merge into one path serving both edges
    p6 = plan(b, PlanParams(levels_m=(32.0,), offset_m=6.0))
    assert len(p6.loops) == 1 and p6.loops[0].n_edges == 2


def test_basin_gives_one_inward_clockwise_loop():
    # a round pool: floor 10 m, walls rising to 0.5 m at radius 12 m
    b = grid(lambda N, E: np.where(np.hypot(N, E) < 12.0, 10.0, 0.5), half_m=20.0, cell_m=0.25)
    p = plan(b, PlanParams(levels_m=(4.0,), offset_m=2.0, launch_ne_m=(0.0, 0.0)))
    assert len(p.loops) == 1
    lp = p.loops[0]
    rc = np.hypot(*lp.contour.T)
    rp = np.hypot(*lp.path.T)
    # the wall sits between the nodes at r < 12 and r >= 12 m
    assert rc.mean() == pytest.approx(12.0, abs=0.3)
    assert rp.max() == pytest.approx(rc.min() - 2.0, abs=0.3)
    # clockwise along the walls seen from inside: positive area in (north, east)
    assert signed_area_ne(lp.path) > 0
    assert signed_area_ne(lp.path) == pytest.approx(np.pi * (rc.mean() - 2.0) ** 2, rel=0.05)


def test_grid_cut_by_its_boundary_gives_open_edges():
    # a ridge running north-south through the whole grid
    b = grid(lambda N, E: np.minimum(20.0 + 0.5 * np.abs(E), 40.0), half_m=30.0, cell_m=0.5)
    sl = GridSlicer(b.north, b.east, b.depth)
    edges = sl.edges(25.0)
    assert len(edges) == 2 and not any(e.closed for e in edges)
    p = plan(b, PlanParams(levels_m=(25.0,), offset_m=3.0))
    assert len(p.loops) == 2
    for lp in p.loops:
        assert not lp.closed
        # offset 3 m outward from |E| = 10 m, clipped to the grid's north extent
        assert np.abs(lp.path[:, 1]) == pytest.approx(13.0, abs=0.01)
        assert lp.path[:, 0].min() == pytest.approx(-30.0, abs=0.01)
        assert lp.path[:, 0].max() == pytest.approx(30.0, abs=0.01)
        # rock on the left: on the east flank (e = +13) the track runs north
        d = lp.path[-1] - lp.path[0]
        assert np.sign(d[0]) == (1 if lp.path[0, 1] > 0 else -1)
        # an open profile starts at its first point and ends at its last
        assert np.allclose(lp.start, lp.path[0])


def test_small_basin_collapses_and_is_reported():
    # two pits in a 2 m shelf: r = 8 m (followable at Ω = 2 m) and r = 1.5 m (the inward
    # offset collapses)
    def depth(N, E):
        big = np.hypot(N, E + 8.0) < 8.0
        small = np.hypot(N, E - 8.0) < 1.5
        return np.where(big | small, 10.0, 2.0)

    b = grid(depth, half_m=20.0, cell_m=0.25)
    p = plan(b, PlanParams(levels_m=(5.0,), offset_m=2.0, launch_ne_m=(0.0, -8.0)))
    assert len(p.loops) == 1
    assert np.hypot(*(p.loops[0].path - [0.0, -8.0]).T).max() == pytest.approx(6.0, abs=0.3)
    assert p.edge_counts == ((2, 0),)
    msgs = [d for d in p.dropped if "cannot be followed" in d]
    # the small pit's edge: a circle of radius ~1.5 m (length ~9.7 m) around (0, 8)
    assert len(msgs) == 1 and "(9.7 m)" in msgs[0]
    with pytest.raises(PlanningError, match="no followable loop"):
        plan(b, PlanParams(levels_m=(5.0,), offset_m=9.0, launch_ne_m=(0.0, -8.0)))


@pytest.mark.parametrize(
    ("slope", "levels", "kept"), [(0.4, (24.0, 26.0), False), (3.0, (26.0, 32.0), True)]
)
def test_path_on_a_gentle_slope_too_close_to_the_seabed_is_dropped(slope, levels, kept):
    """Ω is kept horizontally from the contour; on a gentle flank the prior stays close under
    the path: at Ω = 2 m on a 0.4 slope the flank is 0.74 m from it (the seabed under it
    0.8 m deeper), within the 1.25 m seabed clearance: dropped. On a 3.0 slope it is 1.9 m
    away (and the seabed 6 m deeper): kept."""
    b = grid(lambda N, E: np.minimum(20.0 + slope * np.hypot(N, E), 40.0), half_m=25.0, cell_m=0.25)
    params = PlanParams(levels_m=levels, offset_m=2.0)
    if kept:
        p = plan(b, params)
        assert len(p.loops) == 2 and p.dropped == () and p.warnings == ()
        return
    with pytest.raises(PlanningError, match="no followable loop") as err:
        plan(b, params)
    # the error names the check that dropped every path, and the option to change
    assert err.value.where == "--seabed-clearance-m"
    assert "2 path(s) run within 1.25 m of the seabed over more than 5%" in str(err.value)
    p = plan(b, PlanParams(levels_m=levels, offset_m=2.0, max_seabed_fraction=1.0))
    assert len(p.loops) == 2  # reported instead when the fraction allowed is 100 %
    assert len(p.warnings) == 2
    assert all("within 1.25 m of the seabed over 100% of its length" in w for w in p.warnings)


def _flank(slope_deg: float, cell_m: float = 0.25):
    """A cone of constant ``slope_deg`` from a 10 m summit to a 60 m base, and the level of
    its 15 m-radius contour."""
    s = math.tan(math.radians(slope_deg))
    b = grid(lambda N, E: np.minimum(10.0 + s * np.hypot(N, E), 60.0), half_m=80.0, cell_m=cell_m)
    return b, 10.0 + s * 15.0


@pytest.mark.parametrize("slope_deg", [10.0, 20.0, 45.0])
def test_cone_bias_on_a_straight_flank(slope_deg):
    """The beam's lower edge (β/2 below horizontal) meets a flank of slope s, at Ω from the
    contour, Ω·tan(β/2)/(tan s + tan(β/2)) short of it."""
    b, level = _flank(slope_deg)
    omega, beta = 20.0, math.radians(3.0)
    cp = plan(b, PlanParams(offset_m=omega, levels_m=(level,), seabed_clearance_m=0.0))
    bias = cone_bias(b, cp.loops[0], omega, beta)
    s, t = math.tan(math.radians(slope_deg)), math.tan(0.5 * beta)
    assert len(bias) > 20
    assert np.median(bias) == pytest.approx(omega * t / (s + t), abs=0.3)


@pytest.mark.parametrize(
    ("slope_deg", "beam_deg", "warned"), [(10.0, 3.0, True), (70.0, 3.0, False), (10.0, 0.5, False)]
)
def test_cone_bias_warning_on_gentle_flanks_only(slope_deg, beam_deg, warned):
    """A loop is warned about when the beam meets its flank more than the distance tolerance
    (0.5 m) before the contour: a 10° flank at Ω = 20 m with a 3° beam (2.6 m), not a 70°
    flank (0.2 m) nor a 0.5° beam (0.4 m)."""
    b, level = _flank(slope_deg, cell_m=0.5)
    cp = plan(b, PlanParams(offset_m=20.0, levels_m=(level,), seabed_clearance_m=0.0))
    msgs = cone_bias_warnings(b, cp, beam_deg, 0.5)
    assert len(msgs) == int(warned), msgs
    if warned:
        # 2.59 m analytic; the march along the beam in 0.25 m steps finds the hit up to a step late
        assert f"the {beam_deg:g}° sonar beam" in msgs[0] and "about 2.5 m short" in msgs[0]
