"""Embedded default worlds and their committed files (issue 2 §5)."""

from __future__ import annotations

import contourpy
import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from auvcover.bathymetry import builtin, depth_at, load, solid_mesh


def test_seamount_depths_loops_and_concave_bay():
    b = load("builtin:seamount")
    assert b is builtin("seamount")
    assert b.depth.shape == (226, 226)
    assert b.cell_size_m == pytest.approx(0.4)
    assert b.depth_range_m == (28.0, 40.0)
    assert b.origin.tolist() == [514955.0, 4651955.0, 0.0]
    assert "UTM_Zone_31N" in b.crs
    cg = contourpy.contour_generator(b.east, b.north, b.depth)
    for level in (31.0, 33.0, 35.0):
        lines = cg.lines(level)
        assert len(lines) == 1, level
        np.testing.assert_allclose(lines[0][0], lines[0][-1])  # closed
    poly = Polygon(cg.lines(33.0)[0])
    # the gully: the contour lies well inside its convex hull somewhere
    hull = poly.convex_hull.exterior
    bay = max(hull.distance(Point(c)) for c in poly.exterior.coords)
    assert bay > 5.0
    # rugged flanks: residual from a smoothed copy has a roughness of tenths of a metre
    from scipy.ndimage import gaussian_filter

    flank = (b.depth > 30) & (b.depth < 38)
    rough = (b.depth - gaussian_filter(b.depth, 5))[flank].std()
    assert 0.05 < rough < 0.8


def test_seamount_file_matches_builtin(repo):
    f = load(repo / "bathymetry" / "seamount.xyz")
    b = builtin("seamount")
    np.testing.assert_array_equal(f.origin, b.origin)
    np.testing.assert_array_equal(f.north, b.north)
    np.testing.assert_array_equal(f.east, b.east)
    np.testing.assert_array_equal(f.depth, b.depth)
    assert f.crs == b.crs


def test_pool_slice_and_solid(repo):
    b = builtin("pool")
    section = b.mesh.section(plane_origin=[0, 0, 4.0], plane_normal=[0, 0, 1])
    assert len(section.entities) == 1
    np.testing.assert_allclose(section.bounds[:, :2], [[-2.925, -4.0], [2.925, 4.0]], atol=1e-9)
    assert b.mesh.bounds[0, 2] == pytest.approx(-0.5)
    assert depth_at(b, np.array([0.0, 7.0]), np.array([0.0, 0.0])).tolist() == [5.0, 1.0]
    solid = solid_mesh(b)
    assert solid.is_watertight
    # 20 × 12 m block, 6.5 m tall, minus the pool: 8 m × ∫ (floor + 0.5) dx = 444.8 m³
    assert solid.volume == pytest.approx(20 * 12 * 6.5 - 444.8)
    f = load(repo / "bathymetry" / "pool.obj", file_frame="ned")
    np.testing.assert_allclose(f.mesh.bounds, b.mesh.bounds)
    assert len(f.mesh.faces) == len(b.mesh.faces)


def test_cirs_tank_closes_to_a_solid(cirs_tank_obj):
    solid = solid_mesh(load(cirs_tank_obj, file_frame="ned"))
    assert solid.is_watertight
    assert solid.volume > 0


def test_c_object_cavity(repo):
    b = builtin("c_object")
    m = b.mesh
    assert m.is_watertight
    assert m.volume == pytest.approx(80 * 60 * 2 + 20 * (8 * 2 + 2 * 8 + 6 * 2))
    origins = np.array([[-1.0, 0.0, 0.0]])
    loc, _, _ = m.ray.intersects_location(origins, np.array([[0.0, 0.0, 1.0]]), multiple_hits=True)
    z = np.sort(loc[:, 2])
    # top of the upper arm, its underside (the ceiling), the lower arm's top, then the slab
    np.testing.assert_allclose(z[:3], [10.0, 12.0, 18.0], atol=1e-6)
    assert z[2] - z[1] >= 2 * 2.0 + 1.0  # room for a 1 m vehicle at δv = 2 m from both
    # the C opens to the south: at 15 m depth, going north, the first hit is the back wall
    loc, _, _ = m.ray.intersects_location(np.array([[-20.0, 0.0, 15.0]]), np.array([[1.0, 0, 0]]))
    assert loc[:, 0].min() == pytest.approx(2.0)
    f = load(repo / "bathymetry" / "c_object.obj", file_frame="ned")
    assert f.mesh.is_watertight and f.mesh.volume == pytest.approx(m.volume)


def test_pier_extents(repo):
    b = builtin("pier")
    assert b.mesh.is_watertight
    loc, _, _ = b.mesh.ray.intersects_location(
        np.array([[-20.0, 0.0, 5.0], [0.0, -20.0, 5.0]]),
        np.array([[1.0, 0, 0], [0, 1.0, 0]]),
        multiple_hits=False,
    )
    np.testing.assert_allclose(loc[:, :2], [[-6.0, 0.0], [0.0, -3.0]], atol=1e-9)
    assert b.mesh.bounds[0, 2] == pytest.approx(-1.0)
    assert depth_at(b, np.array([10.0]), np.array([10.0]))[0] == pytest.approx(15.0)
    f = load(repo / "bathymetry" / "pier.obj", file_frame="ned")
    np.testing.assert_allclose(f.mesh.bounds, b.mesh.bounds)


def test_unknown_builtin():
    from auvcover.errors import BathymetryError

    with pytest.raises(BathymetryError, match="seamount, pool, c_object, pier"):
        load("builtin:wreck")
