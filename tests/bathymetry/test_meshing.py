"""Surface and solid meshes, depth lookups and the degraded prior (issue 2 §2)."""

from __future__ import annotations

import numpy as np
import pytest

from auvcover.bathymetry import Bathymetry, degrade, depth_at, solid_mesh, surface_mesh
from auvcover.bathymetry.config import PriorConfig


def _paraboloid(holes: bool = False) -> Bathymetry:
    north = np.linspace(-20.0, 20.0, 81)
    east = np.linspace(-30.0, 30.0, 121)
    gn, ge = np.meshgrid(north, east, indexing="ij")
    depth = 10.0 + 0.01 * (gn**2 + ge**2)
    if holes:
        depth[30:40, 50:60] = np.nan  # an island of no-data
        depth[0:5, 0:5] = np.nan  # a bite out of a corner
        depth[60, 100] = np.nan  # a single missing node
        depth[70, 20] = depth[71, 21] = np.nan  # a diagonal pair: pinches to resolve
    return Bathymetry(source="test", origin=np.zeros(3), north=north, east=east, depth=depth)


def test_surface_mesh_counts_and_normals():
    b = _paraboloid(holes=True)
    m = surface_mesh(b)
    ok = np.isfinite(b.depth)
    cells = ok[:-1, :-1] & ok[1:, :-1] & ok[:-1, 1:] & ok[1:, 1:]
    assert len(m.faces) == 2 * int(cells.sum())
    assert np.all(m.face_normals[:, 2] < 0)
    assert surface_mesh(b) is m  # cached


@pytest.mark.parametrize("holes", [False, True])
def test_solid_is_watertight_with_expected_volume(holes):
    b = _paraboloid(holes)
    base = 25.0
    solid = solid_mesh(b, base)
    assert solid.is_watertight
    assert solid.is_winding_consistent
    # ∫ (base − depth) dA over the meshed cells, by the midpoint rule on each cell
    d = b.depth
    mid = 0.25 * (d[:-1, :-1] + d[1:, :-1] + d[:-1, 1:] + d[1:, 1:])
    area = np.outer(np.diff(b.north), np.diff(b.east))
    expected = np.nansum((base - mid) * area)
    assert solid.volume == pytest.approx(expected, rel=0.01)
    if not holes:
        analytic = 40 * 60 * 25 - (10 * 40 * 60 + 0.01 * (60 * 40**3 / 12 + 40 * 60**3 / 12))
        assert solid.volume == pytest.approx(analytic, rel=0.01)


def test_solid_default_base_is_one_metre_below():
    solid = solid_mesh(_paraboloid())
    assert solid.bounds[1, 2] == pytest.approx(np.nanmax(_paraboloid().depth) + 1.0)


def test_depth_at_grid_bilinear_and_nan():
    b = _paraboloid(holes=True)
    qn = np.array([0.0, 0.25, -20.0, 20.0, 25.0, -3.0])
    qe = np.array([0.0, 0.25, -30.0, 30.0, 0.0, -3.0])
    got = depth_at(b, qn, qe)
    assert got[0] == pytest.approx(10.0)
    # bilinear between nodes 0 and 0.5 m: the paraboloid's bilinear interpolant
    assert got[1] == pytest.approx(10.0 + 0.01 * (0.5 * 0.25 + 0.5 * 0.25), abs=1e-12)
    assert got[3] == pytest.approx(10.0 + 0.01 * (400 + 900))
    assert np.isnan(got[2])  # in the bitten-off corner
    assert np.isnan(got[4])  # outside
    assert np.isnan(got[5])  # inside the no-data island


def test_depth_at_mesh_matches_grid():
    b = _paraboloid()
    mesh_b = Bathymetry(source="m", origin=np.zeros(3), mesh=surface_mesh(b))
    rng = np.random.default_rng(3)
    qn, qe = rng.uniform(-19, 19, 50), rng.uniform(-29, 29, 50)
    np.testing.assert_allclose(depth_at(mesh_b, qn, qe), depth_at(b, qn, qe), atol=0.02)


def test_degrade_grid():
    b = _paraboloid()
    prior = PriorConfig(coarsen_m=2.0, offset_n_m=1.5, offset_e_m=-2.0, offset_d_m=0.5, noise_m=0.1)
    p = degrade(b, prior, np.random.default_rng(0))
    assert p.cell_size_m == pytest.approx(2.0)
    np.testing.assert_allclose(p.north[[0, -1]], [-18.5, 21.5])
    np.testing.assert_allclose(p.east[[0, -1]], [-32.0, 28.0])
    # without noise: the shifted prior is the truth (box-averaged) at the prior's nodes
    clean = degrade(
        b,
        PriorConfig(coarsen_m=2.0, offset_n_m=1.5, offset_e_m=-2.0, offset_d_m=0.5),
        np.random.default_rng(0),
    )
    gn, ge = np.meshgrid(p.north - 1.5, p.east + 2.0, indexing="ij")
    interior = (slice(2, -2), slice(2, -2))
    bias = (clean.depth - 0.5 - depth_at(b, gn, ge))[interior]
    assert np.abs(bias).max() < 0.02  # box average of a paraboloid over 2 m: +0.0067 m
    noise = p.depth - clean.depth
    assert noise.std() == pytest.approx(0.1, rel=0.05)
    assert len(p.notes) == 3
    again = degrade(b, prior, np.random.default_rng(0))
    np.testing.assert_array_equal(again.depth, p.depth)


def test_degrade_mesh_shift_and_cluster():
    b = Bathymetry(source="m", origin=np.zeros(3), mesh=surface_mesh(_paraboloid()))
    p = degrade(b, PriorConfig(coarsen_m=2.0, offset_d_m=1.0), np.random.default_rng(0))
    assert len(p.mesh.vertices) < len(b.mesh.vertices) / 10
    assert p.depth_range_m[0] == pytest.approx(11.0, abs=0.1)
