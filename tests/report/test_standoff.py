"""3D standoff and hull clearance (report/standoff.py) against exact references."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from auvcover.report import report
from auvcover.report import standoff as so
from auvcover.report.standoff import SurfaceIndex, hull_clearance_3d, standoff_3d
from auvcover.report.synthetic import cylinder_mesh


def _box_world() -> trimesh.Trimesh:
    """A floor at 10 m depth and a wall at north = 5 m (NED), as big open quads."""
    floor = trimesh.Trimesh(
        [[-20, -20, 10], [20, -20, 10], [20, 20, 10], [-20, 20, 10]], [[0, 1, 2], [0, 2, 3]]
    )
    wall = trimesh.Trimesh(
        [[5, -20, -1], [5, 20, -1], [5, 20, 20], [5, -20, 20]], [[0, 1, 2], [0, 2, 3]]
    )
    return trimesh.util.concatenate([floor, wall])


def test_standoff_matches_trimesh_exact_distance():
    mesh = cylinder_mesh(10.0, 10.0, 30.0, 128, 40)
    rng = np.random.default_rng(1)
    r = rng.uniform(11.0, 20.0, 300)
    a = rng.uniform(0.0, 2.0 * np.pi, 300)
    pose = np.column_stack([r * np.cos(a), r * np.sin(a), rng.uniform(5.0, 35.0, 300), a])
    index = SurfaceIndex.of(mesh)
    got = index.nearest(pose[:, :3])[0]
    _, ref, _ = trimesh.proximity.closest_point(mesh, pose[:, :3])
    assert np.max(np.abs(got - ref)) < 1e-3
    # the mount 0.5 m along the heading (radially out here) is 0.5 m farther (random poses:
    # no track to interpolate along, every sample exact)
    stride, so._STRIDE = so._STRIDE, 1
    try:
        out = standoff_3d(index, pose, 0.5)
    finally:
        so._STRIDE = stride
    side = (pose[:, 2] > 10.5) & (pose[:, 2] < 29.5)  # beside the wall, not over the ends
    np.testing.assert_allclose(out[side] - got[side], 0.5, atol=2e-3)


def test_hull_clearance_box_against_a_wall_and_a_floor():
    index = SurfaceIndex.of(_box_world())
    yaw = math.radians(30.0)
    pose = np.array([[0.0, 0.0, 4.0, yaw], [0.0, 0.0, 8.0, yaw], [4.5, 0.0, 4.0, 0.0]])
    got = hull_clearance_3d(index, pose, (1.5, 1.0, 1.0))
    # wall: 5 m minus the box's north extent 0.75·cos 30° + 0.5·sin 30°
    assert got[0] == pytest.approx(5.0 - (0.75 * math.cos(yaw) + 0.5 * math.sin(yaw)), abs=1e-6)
    # floor 2 m below the origin, half height 0.5 m
    assert got[1] == pytest.approx(1.5, abs=1e-6)
    # the wall cuts 0.25 m into the bow
    assert got[2] == pytest.approx(-0.25, abs=1e-6)
    assert np.isnan(hull_clearance_3d(index, np.full((1, 4), np.nan), (1.5, 1.0, 1.0))[0])


def test_report_standoff_section(circle, small_cylinder):
    """Circling at Ω = 5 m beside a cylinder: the 3D standoff is the horizontal distance."""
    doc = report(circle, world_mesh=small_cylinder).doc
    s3 = doc["standoff_3d_m"]
    h = doc["true_distance_error_m"]
    assert h["definition"] == "horizontal, at the vehicle's depth"
    assert s3["n"] == h["n"]
    assert s3["mean"] == pytest.approx(5.0, abs=0.3)
    assert s3["min"] <= s3["p95"] <= s3["max"]
    assert s3["fraction_within_band"] == pytest.approx(1.0)
    no_world = report(circle).doc
    assert no_world["standoff_3d_m"] == {"reason": "no world mesh"}


def test_sparse_evaluation_keeps_the_minimum_exact():
    """Along a track the values between the exact ones are interpolated; the minimum is
    exact (1-Lipschitz bound) and the others within millimetres here."""
    mesh = _box_world()
    index = SurfaceIndex.of(mesh)
    t = np.linspace(0.0, 60.0, 301)
    # a wavy pass along the wall, closest (1.0 m) at t = 31.2 s, off the stride grid
    north = 4.0 - 1.5 * (1.0 - np.cos(2.0 * np.pi * (t - 31.2) / 60.0))
    pose = np.column_stack([north, 0.2 * t - 6.0, np.full_like(t, 4.0), np.zeros_like(t)])
    got = standoff_3d(index, pose, 0.0)
    ref = index.nearest(pose[:, :3])[0]
    assert got.min() == pytest.approx(ref.min(), abs=1e-9)
    assert np.max(np.abs(got - ref)) < 5e-3
    assert so._STRIDE > 1
