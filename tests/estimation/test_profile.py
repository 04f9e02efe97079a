"""Profile estimation: the line fit, region geometry, detection on walls and the C-object."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import trimesh

from auvcover.environment import CurrentConfig
from auvcover.estimation import EstimationConfig, ProfileEstimator, fit_line, regions
from auvcover.mapping import LocalMap, MappingConfig
from auvcover.sensors import NavigationConfig, SonarConfig
from auvcover.sim.navigation import Navigation
from auvcover.sim.sonar import Sonar
from auvcover.sim.vehicle import Vehicle, VehicleState
from auvcover.sim.world import World
from auvcover.vehicle import VehicleConfig

VEH = VehicleConfig()
EST = EstimationConfig()


def box(extent, centre):
    b = trimesh.creation.box(extent)
    b.apply_translation(centre)
    return b


def oblique_wall(d, theta_deg):
    """Wall whose face is x = d + tan(θ)·y in NED around the origin (thickness 1 m)."""
    th = math.radians(theta_deg)
    b = box((1.0, 60.0, 40.0), (d * math.cos(th) + 0.5, 0.0, 0.0))
    b.apply_transform(trimesh.transformations.rotation_matrix(-th, (0, 0, 1)))
    return b


def map_static(world, pose, seconds, sonar_cfg=None, seed=0):
    sonar_cfg = sonar_cfg or SonarConfig()
    sonar = Sonar(sonar_cfg, world, np.random.default_rng(seed))
    lmap = LocalMap(MappingConfig(), sonar_cfg.max_range_m)
    for i in range(round(seconds / 0.1)):
        lmap.insert(sonar.step(i * 0.1, 0.1, pose, pose, pose, pose))
    return lmap


def test_fit_line_corrected_formulas():
    rng = np.random.default_rng(0)
    u = rng.uniform(-3, 3, 50)
    v = 0.4 * u + 2.0 + rng.normal(0, 0.1, 50)
    a, b = fit_line(u, v)
    pa, pb = np.polyfit(u, v, 1)
    assert (a, b) == pytest.approx((pa, pb), rel=1e-10)
    assert all(math.isnan(x) for x in fit_line(np.ones(5), np.arange(5.0)))
    assert all(math.isnan(x) for x in fit_line(np.ones(1), np.ones(1)))


def test_region_boxes_from_hull_and_offset():
    h = regions("horizontal", VEH, 5.0, EST)
    assert set(h) == {"front", "right"}
    lo, hi = h["front"]
    assert lo == pytest.approx([0.75, -1.5, -1.0]) and hi == pytest.approx([10.75, 1.5, 1.0])
    lo, hi = h["right"]
    assert lo == pytest.approx([-1.75, 0.5, -1.0]) and hi == pytest.approx([1.75, 10.5, 1.0])
    v = regions("vertical", VEH, 2.0, EST)
    assert set(v) == {"bottom", "cliff", "ceiling"}
    assert v["ceiling"][0][2] == pytest.approx(-4.5) and v["ceiling"][1][2] == pytest.approx(-0.5)
    with pytest.raises(ValueError):
        regions("diagonal", VEH, 2.0, EST)


@pytest.mark.parametrize("d, theta", [(5.0, 0.0), (4.0, 15.0), (6.0, -20.0), (3.0, 8.0)])
def test_front_fit_on_wall_at_distance_and_angle(d, theta):
    world = World.from_mesh(oblique_wall(d, theta))
    lmap = map_static(world, np.zeros(4), 4.4)  # one 4 s sector mapped
    est = ProfileEstimator("horizontal", 5.0, VEH, EST).update(lmap, np.zeros(4), 4.4)["front"]
    assert est.detected and est.n >= EST.min_points
    assert est.d == pytest.approx(d, abs=0.1)
    assert math.degrees(math.atan(est.a)) == pytest.approx(theta, abs=2.0)


def test_front_slope_sign_when_vehicle_yawed():
    # vehicle yawed 10° to starboard in front of a north-facing wall: the wall recedes to
    # starboard (a > 0), so it must yaw to port (r < 0) by atan(a) to face it
    world = World.from_mesh(box((1.0, 60.0, 40.0), (5.5, 0.0, 0.0)))
    eta = np.array([0.0, 0.0, 0.0, math.radians(10.0)])
    lmap = map_static(world, eta, 4.4)
    est = ProfileEstimator("horizontal", 5.0, VEH, EST).update(lmap, eta, 4.4)["front"]
    assert math.degrees(math.atan(est.a)) == pytest.approx(10.0, abs=2.0)
    assert est.b == pytest.approx(5.0 / math.cos(math.radians(10.0)), abs=0.1)


def test_right_region_detects_adjacent_wall_at_concave_corner():
    corner = trimesh.util.concatenate(
        [box((1.0, 40.0, 40.0), (5.5, 0.0, 0.0)), box((40.0, 1.0, 40.0), (-14.0, 3.5, 0.0))]
    )
    world = World.from_mesh(corner)
    lmap = map_static(world, np.zeros(4), 8.4)
    est = ProfileEstimator("horizontal", 5.0, VEH, EST).update(lmap, np.zeros(4), 8.4)
    assert est["right"].detected
    assert est["right"].d == pytest.approx(3.0, abs=0.15)
    assert est["front"].d == pytest.approx(5.0, abs=0.15)
    lone = World.from_mesh(box((1.0, 40.0, 40.0), (5.5, -18.0, 0.0)))  # no wall on the right
    est = ProfileEstimator("horizontal", 5.0, VEH, EST).update(
        map_static(lone, np.zeros(4), 8.4), np.zeros(4), 8.4
    )
    assert not est["right"].detected


def c_object():
    """A 'C' opening to the south: floor 2 m below, ceiling 2 m above, back wall 3 m ahead
    of a vehicle at (0, 0, 10) heading north."""
    return trimesh.util.concatenate(
        [
            box((16.0, 20.0, 1.0), (-3.0, 0.0, 12.5)),  # floor, top at z = 12
            box((16.0, 20.0, 1.0), (-3.0, 0.0, 7.5)),  # ceiling, underside at z = 8
            box((2.0, 20.0, 6.0), (4.0, 0.0, 10.0)),  # back wall, face at x = 3
        ]
    )


def test_vertical_regions_each_detect_their_surface_on_the_c_object():
    world = World.from_mesh(c_object())
    eta = np.array([0.0, 0.0, 10.0, 0.0])
    lmap = map_static(world, eta, 8.4, SonarConfig(plane="vertical"))
    est = ProfileEstimator("vertical", 2.0, VEH, EST).update(lmap, eta, 8.4)
    for name, dist in (("bottom", 2.0), ("ceiling", 2.0), ("cliff", 3.0)):
        assert est[name].detected, name
        assert est[name].d == pytest.approx(dist, abs=0.15), name
        assert abs(est[name].a) < math.tan(math.radians(3.0)), name
    assert all(math.isfinite(e.t_newest) and e.t_newest <= 8.4 for e in est.values())


def test_update_period_and_newest_time():
    world = World.from_mesh(box((1.0, 40.0, 40.0), (5.5, 0.0, 0.0)))
    sonar = Sonar(SonarConfig(), world, np.random.default_rng(0))
    lmap = LocalMap(MappingConfig(), 20.0)
    pe = ProfileEstimator("horizontal", 5.0, VEH, EST)
    p = np.zeros(4)
    newest = []
    for i in range(120):
        lmap.insert(sonar.step(i * 0.1, 0.1, p, p, p, p))
        out = pe.update(lmap, p, (i + 1) * 0.1)
        assert out["front"].t <= (i + 1) * 0.1 + 1e-9
        assert (i + 1) * 0.1 - out["front"].t < EST.update_period_s + 1e-9
        newest.append(out["front"].t_newest)
    assert pe.update(lmap, p, 12.05) is out  # within the period: the same estimates
    ts = np.array([x for x in newest if math.isfinite(x)])
    assert (np.diff(ts) >= 0).all() and ts[-1] > 10.0


def run_pipeline(seed, steps=150):
    """Vehicle + navigation + sonar + map + estimation, seeded as a mission would be."""
    world = World.from_mesh(c_object())
    ss = np.random.SeedSequence(seed).spawn(3)
    init = VehicleState(np.array([-2.0, 0.0, 10.0, 0.0]), np.zeros(4))
    veh = Vehicle(VEH, CurrentConfig(), np.random.default_rng(ss[0]), init)
    nav = Navigation(NavigationConfig(), np.random.default_rng(ss[1]), init.eta)
    sonar = Sonar(SonarConfig(plane="vertical"), world, np.random.default_rng(ss[2]))
    lmap = LocalMap(MappingConfig(), 20.0)
    pe = ProfileEstimator("vertical", 2.0, VEH, EST)
    ranges, ests = [], []
    for i in range(steps):
        t = i * 0.1
        true0, est0 = veh.state, nav.eta
        true1 = veh.step(np.array([0.2, 0.0, 0.0, 0.0]), 0.1, t)
        est1 = nav.step(true1, veh.ground_velocity, 0.1, t + 0.1)
        b = sonar.step(t, 0.1, true0, true1, est0, est1)
        ranges.append(b.range_m)
        lmap.insert(b)
        ests.append(pe.update(lmap, est1, t + 0.1))
    return np.concatenate(ranges), lmap.occupied_points(), ests


def test_same_seed_same_beams_map_and_estimates():
    r1, m1, e1 = run_pipeline(11)
    r2, m2, e2 = run_pipeline(11)
    r3, _, _ = run_pipeline(12)
    assert np.array_equal(r1, r2, equal_nan=True)
    assert np.array_equal(m1, m2)
    assert e1 == e2 or all(str(a[k]) == str(b[k]) for a, b in zip(e1, e2, strict=True) for k in a)
    assert not np.array_equal(r1, r3, equal_nan=True)
    assert e1[-1]["bottom"].detected and e1[-1]["ceiling"].detected


class _Cells:
    """A map stand-in: the same body-frame cells for every box query (pose = origin)."""

    def __init__(self, pts):
        self.pts = np.asarray(pts, dtype=float)

    def cells_in_box(self, eta, lo, hi):
        inside = np.all((self.pts >= lo) & (self.pts <= hi), axis=1)
        return self.pts[inside], np.zeros(int(inside.sum()))


def _ledge_top_cells():
    """A ledge's top 2 m below the vehicle, its underside (mapped earlier, from below) 3.8 m
    below, and one outlier 1 m below: bottom-region cells every 0.2 m along x."""
    x = np.arange(-2.0, 2.01, 0.2)
    top = np.column_stack([x, np.zeros_like(x), np.full_like(x, 2.0)])
    under = np.column_stack([x, np.zeros_like(x), np.full_like(x, 3.8)])
    return np.vstack([top, under, [[0.3, 0.0, 1.0]]])


def test_nearest_surface_filter_drops_a_hidden_underside_not_the_surface():
    """Vertical mode: the cells of a surface hidden behind the nearest one (an overhang's
    underside seen from its top) are dropped; a lone outlier in front does not hide the
    real surface."""
    cells = _Cells(_ledge_top_cells())
    eta = np.zeros(4)
    on = ProfileEstimator("vertical", 2.0, VEH, EST).update(cells, eta, 0.0)["bottom"]
    off_cfg = EstimationConfig(surface_tolerance_m=0.0)
    off = ProfileEstimator("vertical", 2.0, VEH, off_cfg).update(cells, eta, 0.0)["bottom"]
    assert on.detected and abs(on.d - 2.0) < 0.1 and abs(on.a) < 0.05, on
    assert on.n == 18  # the 17 top cells inside x ∈ ±1.75 m (out of 21) and the outlier
    assert off.d > 2.6, off  # without the filter the underside pulls d̂ far too long
    # horizontal mode keeps every cell (rough flanks are legitimately deep along a strip)
    front = _Cells(_ledge_top_cells()[:, [2, 0, 1]])  # the same cells ahead, along y
    est = ProfileEstimator("horizontal", 2.0, VEH, EST).update(front, eta, 0.0)["front"]
    assert est.n == 2 * 15 + 1 and est.d > 2.6, est  # y ∈ ±1.5 m: 15 cells per layer


def test_nearest_evidence_and_span_of_a_ragged_face():
    """A wall at 5 m with a 0.6 m wide block sticking out to 3.5 m: the line fit still reads
    about the wall, d_near reads the block (its cells are > 10 % of the region's), and the
    span is the share of the region's length along the profile that the cells cover."""
    wall = box((1.0, 60.0, 40.0), (5.5, 0.0, 0.0))
    block = box((1.5, 0.6, 40.0), (4.25, -0.2, 0.0))
    world = World(trimesh.util.concatenate([wall, block]), None)
    pose = np.zeros(4)
    lmap = map_static(world, pose, 24.0)
    est = ProfileEstimator("horizontal", 5.0, VEH, EST).update(lmap, pose, 0.0)
    front = est["front"]
    assert front.detected
    assert 4.2 < front.d < 5.2
    assert front.d_near == pytest.approx(3.5, abs=0.2)
    assert front.span == pytest.approx(1.0, abs=0.12)  # the wall spans the region
    # a 0.6 m pile alone at 3.5 m spans a fifth of the 3 m region
    pile = World(box((1.5, 0.6, 40.0), (4.25, -0.2, 0.0)), None)
    alone = ProfileEstimator("horizontal", 5.0, VEH, EST).update(
        map_static(pile, pose, 24.0), pose, 0.0
    )["front"]
    assert alone.detected and 0.1 < alone.span < 0.3
    # the percentile is a mission key: 0 is the nearest cell, 50 the median
    med = ProfileEstimator("horizontal", 5.0, VEH, replace(EST, near_percentile=50.0))
    assert med.update(lmap, pose, 0.0)["front"].d_near == pytest.approx(5.0, abs=0.2)


@pytest.mark.parametrize(("seconds", "beams", "sure_reads"), [(2.0, 6, math.nan), (4.0, 16, 4.9)])
def test_nearest_evidence_from_sure_cells_ignores_single_outlier_returns(
    seconds, beams, sure_reads
):
    """A wall 5 m ahead mapped for a few seconds after a map reset, then outlier returns at
    3 m (a sonar's random ranges). Where they fall in cells the map knows little of, one
    return makes a cell occupied: d_near reads the outliers as a protrusion at 2.9 m. From
    cells hit at least twice (near_min_occupancy 0.8, as the safety filter's evidence) it
    reads the wall, or nothing while the wall itself is not yet sure."""
    from auvcover.sensors import SonarBatch

    world = World(box((1.0, 60.0, 40.0), (5.5, 0.0, 0.0)), None)
    pose = np.zeros(4)
    lmap = map_static(world, pose, seconds)
    b = np.radians(np.linspace(-14.0, 14.0, beams))
    poses = np.tile(pose, (beams, 1))
    lmap.insert(
        SonarBatch(np.full(beams, seconds), b, np.full(beams, 3.0), poses, poses, "horizontal")
    )
    lmap.flush()
    every = ProfileEstimator("horizontal", 5.0, VEH, EST).update(lmap, pose, seconds)["front"]
    sure = ProfileEstimator("horizontal", 5.0, VEH, replace(EST, near_min_occupancy=0.8)).update(
        lmap, pose, seconds
    )["front"]
    assert every.d_near == pytest.approx(2.9, abs=0.15)
    if math.isnan(sure_reads):
        assert math.isnan(sure.d_near)
    else:
        assert sure.d_near == pytest.approx(sure_reads, abs=0.2)
    assert sure.d == every.d  # the line fit is the same


SUPPORT = (math.sqrt(3.0) * MappingConfig().resolution_m, 2.0 * math.radians(1.8))


@pytest.mark.parametrize("protrusion", [False, True])
def test_nearest_evidence_needs_a_neighbouring_cell_not_a_lone_echo(protrusion):
    """Spurious echoes (a sonar's outliers: one return at a random range, a lone cell in the
    water) against a wall 5 m ahead mapped for 2 s after a map reset, every cell of it hit
    once: d_near from every cell reads an echo; with the support rule (another occupied
    cell within the spacing of neighbouring beams at that range) it reads the wall, and a
    block sticking out to 3.5 m, also seen once, still reads as the protrusion it is."""
    from auvcover.sensors import SonarBatch

    parts = [box((1.0, 60.0, 40.0), (5.5, 0.0, 0.0))]
    if protrusion:
        parts.append(box((1.5, 0.6, 40.0), (4.25, -0.2, 0.0)))
    world = World(trimesh.util.concatenate(parts), None)
    pose = np.zeros(4)
    lmap = map_static(world, pose, 2.0)
    # four echoes to starboard, where the sweep has not yet passed (unknown cells: one
    # return makes them occupied), > 0.6 m from each other and > 1 m before any surface
    b = np.radians([0.0, 10.0, 20.0, 30.0])
    r = np.array([1.6, 2.6, 1.8, 2.8])
    poses = np.tile(pose, (4, 1))
    lmap.insert(SonarBatch(np.full(4, 2.0), b, r, poses, poses, "horizontal"))
    lmap.flush()
    every = ProfileEstimator("horizontal", 5.0, VEH, EST).update(lmap, pose, 2.0)["front"]
    supported = ProfileEstimator("horizontal", 5.0, VEH, EST, support_m=SUPPORT).update(
        lmap, pose, 2.0
    )["front"]
    assert every.d_near < 3.4  # an echo
    assert supported.d_near == pytest.approx(3.5 if protrusion else 4.9, abs=0.2)
    assert supported.d == every.d  # the line fit is the same
