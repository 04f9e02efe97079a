"""Transits: straight when clear, over or around when the prior is in the way."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from auvcover.planning.slicing import GridSlicer
from auvcover.planning.transits import GridClearance, plan_transit

from .helpers import grid


def _world(summit_m: float):
    # a 10 m-radius flat-topped mound (summit_m) on a 30 m plain
    b = grid(lambda N, E: np.where(np.hypot(N, E) < 10.0, summit_m, 30.0), half_m=40.0, cell_m=0.5)
    sl = GridSlicer(b.north, b.east, b.depth)
    return b, GridClearance(b.north, b.east, b.depth, clearance_m=1.5), sl.solid


def test_clear_segment_is_direct():
    _, model, rock_at = _world(20.0)
    a, b = np.array([-30.0, -30.0, 25.0]), np.array([-30.0, 30.0, 25.0])
    t, warn = plan_transit(a, b, model, rock_at, 4.5, 0.5)
    assert t.resolution == "direct" and warn is None
    assert t.length_m == pytest.approx(60.0)


def test_blocked_segment_goes_over():
    _, model, rock_at = _world(20.0)
    a, b = np.array([0.0, -25.0, 25.0]), np.array([0.0, 25.0, 25.0])
    t, warn = plan_transit(a, b, model, rock_at, 4.5, 0.5)
    assert t.resolution == "over" and warn is None
    # the cruise depth clears the 20 m summit by the 1.5 m clearance
    assert t.waypoints[:, 2].min() == pytest.approx(18.5, abs=0.01)
    assert t.length_m == pytest.approx(50.0 + 2 * 6.5, abs=0.01)


def test_obstacle_breaking_the_surface_goes_around():
    b, model, rock_at = _world(0.5)
    a, c = np.array([0.0, -25.0, 25.0]), np.array([0.0, 25.0, 25.0])
    t, warn = plan_transit(a, c, model, rock_at, 4.5, 0.5)
    assert t.resolution == "around" and warn is None
    route = shapely.LineString(t.waypoints[:, :2])
    # it keeps at least 3/4 of the margin from the island's rock at that depth
    assert route.distance(rock_at(25.0)) >= 0.75 * 4.5 - 1e-6
    # and is not much longer than the half circle around the grown island
    assert t.length_m < 2 * 25.0 * 1.25
    assert model.segment_clear(t.waypoints, 0.5)


def test_sample_polyline3d_points_and_end_distances():
    from auvcover.planning.transits import sample_polyline3d

    wp = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 1.5, 0.0]])
    s = sample_polyline3d(wp, 1.0)
    # 2 points on the 2 m leg, none on the repeated vertex, 2 on the 1.5 m leg (0.75 m apart)
    assert np.allclose(s[:, :3], [[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 0.75, 0], [2, 1.5, 0]])
    assert np.allclose(s[:, 3], [0.0, 1.0, 1.5, 0.75, 0.0])
