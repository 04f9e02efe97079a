"""Invariants over seeded random terrains: loops closed and on their plane, paths Ω from the
rock, the chosen order no worse than random orders (paper §5.1)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from auvcover.bathymetry import depth_at
from auvcover.planning import PlanParams, chain_cost, plan
from auvcover.planning.offset import PathPiece
from auvcover.planning.slicing import GridSlicer

from .helpers import islands, random_terrain

SEEDS = [1, 2, 3, 4]


@pytest.mark.parametrize("seed", SEEDS)
def test_loops_closed_on_their_plane_and_at_omega(seed):
    b = random_terrain(seed)
    params = PlanParams(offset_m=3.0, levels_m=(36.0, 33.0))
    p = plan(b, params)
    sl = GridSlicer(b.north, b.east, b.depth)
    assert len(p.loops) >= 1
    for lp in p.loops:
        assert lp.closed and np.array_equal(lp.path[0], lp.path[-1])
        # the edge lies on its plane (bilinear depth of the prior at its points)
        d = depth_at(b, lp.contour[:, 0], lp.contour[:, 1])
        assert np.nanmax(np.abs(d - lp.depth_m)) < 0.05
        # the path keeps Ω from the rock at that depth, everywhere
        rock = sl.solid(lp.depth_m)
        dist = shapely.distance(rock, shapely.points(lp.path))
        assert dist.min() == pytest.approx(3.0, abs=0.03)
        assert dist.max() == pytest.approx(3.0, abs=0.03)


@pytest.mark.parametrize("seed", SEEDS)
def test_chosen_order_no_worse_than_random_orders(seed):
    b = islands(seed)
    # ordering only: at Ω = 1 m the paths on these gentle islands lie near the seabed
    params = PlanParams(
        offset_m=1.0, levels_m=(37.0,), launch_ne_m=(-55.0, -55.0), seabed_clearance_m=0.0
    )
    p = plan(b, params)
    pieces = [PathPiece(lp.path, lp.closed) for lp in p.loops]
    n = len(pieces)
    assert n == 9
    launch = np.array([-55.0, -55.0])
    chosen = chain_cost(pieces, list(range(n)), launch)
    rng = np.random.default_rng(seed)
    costs = [chain_cost(pieces, list(rng.permutation(n)), launch) for _ in range(20)]
    assert chosen <= min(costs) + 1e-6
    # the transits of the plan are those moves (direct ones are straight)
    direct = [t for t in p.transits if t.resolution == "direct"]
    assert all(len(t.waypoints) == 2 for t in direct)


def test_deepest_first_and_shallowest_first():
    b = random_terrain(5)
    deep = plan(b, PlanParams(offset_m=3.0, levels_m=(33.0, 36.0)))
    shallow = plan(b, PlanParams(offset_m=3.0, levels_m=(33.0, 36.0), order="shallowest-first"))
    assert deep.levels_m == (36.0, 33.0) and shallow.levels_m == (33.0, 36.0)
    assert [lp.depth_m for lp in deep.loops] == sorted(
        (lp.depth_m for lp in deep.loops), reverse=True
    )
    # every next start is the closest point of the next path to where the previous loop ended
    for prev, nxt in zip(deep.loops[:-1], deep.loops[1:], strict=True):
        d_start = np.hypot(*(nxt.start - prev.end))
        d_any = np.hypot(*(nxt.path - prev.end).T).min()
        assert d_start <= d_any + 1e-6
