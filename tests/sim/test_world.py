"""World ray casting, clearance and true following distance (sim/world.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from auvcover.environment import WorldConfig
from auvcover.sim.world import World, load_world, sphere_directions


def wall_world(x_face: float = 5.0, yaw_rad: float = 0.0, cfg: WorldConfig | None = None) -> World:
    """A 1 m thick, 40 × 40 m wall whose near face is x = x_face, rotated by yaw about z."""
    box = trimesh.creation.box((1.0, 40.0, 40.0))
    box.apply_translation((x_face + 0.5, 0.0, 0.0))
    box.apply_transform(trimesh.transformations.rotation_matrix(yaw_rad, (0, 0, 1)))
    return World.from_mesh(box, cfg)


def test_cast_exact_and_max_range():
    w = wall_world(5.0)
    o = np.zeros((3, 3))
    d = np.array([[1.0, 0, 0], [-1.0, 0, 0], [math.cos(0.5), math.sin(0.5), 0]])
    r = w.cast(o, d, 20.0)
    assert r[0] == pytest.approx(5.0, abs=1e-5)
    assert np.isnan(r[1])
    assert r[2] == pytest.approx(5.0 / math.cos(0.5), abs=1e-5)
    assert np.isnan(w.cast(o[:1], d[:1], 4.0)[0])


def test_sphere_directions_unit_and_spread():
    d = sphere_directions(256)
    assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
    assert np.linalg.norm(d.mean(axis=0)) < 0.01


@pytest.mark.parametrize("psi", [0.0, 0.7])
def test_clearance_parallel_face_is_exact(psi):
    # wall 3 m ahead of a 1.5 m long hull centred at the origin: 3 - 0.75 = 2.25 m
    w = wall_world(3.0, yaw_rad=psi)
    eta = np.array([0.0, 0.0, 0.0, psi])
    assert w.clearance(eta, (1.5, 1.0, 1.0)) == pytest.approx(2.25, abs=1e-4)


def test_clearance_oblique_plane_is_exact():
    # plane rotated 40° about z, 2 m from the origin: box-to-plane distance is
    # 2 - (0.75 cos40 + 0.5 sin40) (support function of the hull box)
    phi = math.radians(40.0)
    w = wall_world(2.0, yaw_rad=phi)
    exact = 2.0 - (0.75 * math.cos(phi) + 0.5 * math.sin(phi))
    assert w.clearance(np.zeros(4), (1.5, 1.0, 1.0)) == pytest.approx(exact, abs=1e-6)


def test_clearance_finds_a_ridge_between_the_rays(corner_ridge):
    # a knife-edge ridge along z whose edge is 0.6 m off the hull's starboard-forward corner,
    # on the corner's diagonal: a 256-ray fan from the centre misses the edge by centimetres,
    # the exact query does not
    w = World.from_mesh(corner_ridge)
    got = w.clearance(np.zeros(4), (1.5, 1.0, 1.0))
    assert got == pytest.approx(0.6, abs=1e-6)
    assert w._penetration(np.zeros(4), np.array([0.75, 0.5, 0.5])) > 0.6 + 0.02


def test_clearance_penetration_negative_and_far_capped():
    w = wall_world(0.5)  # face cuts the hull (front at x = 0.75)
    assert w.clearance(np.zeros(4), (1.5, 1.0, 1.0)) == pytest.approx(-0.25, abs=0.05)
    far = wall_world(50.0, cfg=WorldConfig(clearance_search_m=5.0))
    assert far.clearance(np.zeros(4), (1.5, 1.0, 1.0)) == 5.0


def test_following_distance_planes():
    w = wall_world(5.0)
    assert w.following_distance(np.zeros(4), "horizontal", 20.0) == pytest.approx(5.0, abs=1e-5)
    # heading 60° away from the wall: the ±90° fan still sees it perpendicularly (5° rays)
    d60 = w.following_distance(np.array([0, 0, 0, math.radians(60)]), "horizontal", 20.0)
    assert d60 == pytest.approx(5.0, abs=1e-4)
    # facing away: nothing within the forward half-plane
    assert math.isnan(w.following_distance(np.array([0, 0, 0, math.pi]), "horizontal", 20.0))
    floor = trimesh.creation.box((40.0, 40.0, 1.0))
    floor.apply_translation((0.0, 0.0, 3.5))  # top face at depth 3
    wf = World.from_mesh(floor)
    assert wf.following_distance(np.zeros(4), "vertical", 20.0) == pytest.approx(3.0, abs=1e-5)
    assert math.isnan(wf.following_distance(np.zeros(4), "horizontal", 20.0))


def test_load_world_builtin_c_object_and_degraded_seamount_prior():
    from auvcover.bathymetry.config import PriorConfig
    from auvcover.sim.world import load_world

    c = load_world(WorldConfig(source="builtin:c_object"), ".", np.random.default_rng(0))
    # inside the C at 15 m: lower arm top 18 m (3 m below), upper arm underside 12 m, back
    # wall face at north 2 m
    eta = np.array([-1.0, 0.0, 15.0, 0.0])
    assert c.following_distance(eta, "vertical", 20.0) == pytest.approx(3.0, abs=1e-4)
    assert c.cast(eta[None, :3], np.array([[1.0, 0, 0]]), 20.0)[0] == pytest.approx(3.0, abs=1e-4)
    cfg = WorldConfig(source="builtin:seamount", prior=PriorConfig(coarsen_m=2.0, offset_n_m=1.0))
    s = load_world(cfg, ".", np.random.default_rng(0))
    assert s.truth is not None and s.truth.cell_size_m == pytest.approx(0.4)
    assert s.prior.cell_size_m == pytest.approx(2.0, rel=0.05)
    n, e = s.truth.north[112], s.truth.east[120]  # a grid node: the mesh passes through it
    down = s.cast(np.array([[n, e, 0.0]]), np.array([[0.0, 0.0, 1.0]]), 100.0)[0]
    assert down == pytest.approx(s.truth.depth[112, 120], abs=1e-3)


def test_grid_no_data_is_land_in_the_true_world(tmp_path):
    """As in planning, no-data is rock: an island of no-data in a flat 30 m grid is a wall
    the horizontal sonar sees, from the seabed up through the surface."""
    n = e = np.arange(0.0, 101.0, 2.0)
    N, E = np.meshgrid(n, e, indexing="ij")
    depth = np.full(N.shape, 30.0)
    depth[np.hypot(N - 50.0, E - 50.0) < 20.0] = np.nan  # the island, r ≈ 20 m
    path = tmp_path / "island.asc"
    with open(path, "w") as f:
        f.write(f"ncols {len(e)}\nnrows {len(n)}\nxllcorner -1\nyllcorner -1\ncellsize 2\n")
        f.write("NODATA_value -9999\n")
        z = np.nan_to_num(-depth, nan=-9999.0)[::-1]  # rows from the north
        np.savetxt(f, z, fmt="%.1f")
    world = load_world(WorldConfig(source=str(path)), tmp_path, np.random.default_rng(0))
    for d in (2.0, 15.0, 29.0):  # near the surface, mid-water, just above the seabed
        eta = np.array([50.0, 5.0, d, 0.5 * math.pi])  # west of it, heading east
        dist = world.following_distance(eta, "horizontal", 40.0)
        assert 22.0 < dist < 27.0, (d, dist)  # the wall lies 1–2 cells inside r = 20 m


def test_the_exact_query_is_built_once_per_mesh_content():
    # a generated world's prior is its truth: the world and the vehicle's prior share one
    # hierarchy (its build is the cost); a different mesh gets its own
    from auvcover.proximity import mesh_proximity

    a = trimesh.creation.box((1.0, 2.0, 3.0))
    b = a.copy()
    c = trimesh.creation.box((1.0, 2.0, 3.5))
    pa = mesh_proximity(a.vertices, a.faces)
    assert mesh_proximity(b.vertices, b.faces) is pa
    assert mesh_proximity(c.vertices, c.faces) is not pa
    d, q = pa.box_distance(np.array([3.0, 0.0, 0.0]), 0.0, np.array([0.75, 0.5, 0.5]))
    assert d == pytest.approx(3.0 - 0.75 - 0.5, abs=1e-9) and q[0] == pytest.approx(0.5)
