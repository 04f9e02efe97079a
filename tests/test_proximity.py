"""The exact box/point-to-mesh distance (auvcover.proximity): tiled hierarchies give the
whole mesh's answer, within a bounded number of built faces."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from auvcover.bathymetry.meshing import grid_surface_arrays
from auvcover.proximity import MeshProximity, box_gap

HALF = np.array([0.75, 0.5, 0.5])


@pytest.fixture(scope="module")
def rough_site() -> trimesh.Trimesh:
    """A rough seabed (0.5 m cells, 0.3 m relief) with piles and a block standing on it:
    slopes, vertical walls and edges, 26 000 faces."""
    rng = np.random.default_rng(7)
    north = np.arange(0.0, 60.0, 0.5)
    east = np.arange(0.0, 40.0, 0.5)
    depth = 20.0 + 0.3 * rng.standard_normal((len(north), len(east)))
    v, f = grid_surface_arrays(north, east, depth)
    parts = [trimesh.Trimesh(v, f, process=False)]
    for n, e in ((15.0, 10.0), (30.0, 25.0), (45.0, 12.0)):
        pile = trimesh.creation.cylinder(radius=0.6, height=14.0, sections=48)
        pile.apply_translation((n, e, 13.0))
        parts.append(pile)
    block = trimesh.creation.box((6.0, 3.0, 5.0))
    block.apply_translation((40.0, 30.0, 17.5))
    parts.append(block)
    return trimesh.util.concatenate(parts)


def test_tiled_distances_are_the_whole_meshs(rough_site):
    v, f = rough_site.vertices, rough_site.faces
    whole = MeshProximity(v, f, budget_faces=10**9)
    # the budget strict (no working set kept beyond it): the cache's worst case
    tiled = MeshProximity(v, f, tile_faces=1024, budget_faces=4096, recent_queries=0)
    assert len(whole.tiles) == 1 and len(tiled.tiles) >= 24
    # every face in exactly one tile, none above the tile size
    every = np.sort(np.concatenate(tiled.tiles))
    assert np.array_equal(every, np.arange(len(f)))
    assert max(len(t) for t in tiled.tiles) <= 1024

    rng = np.random.default_rng(3)
    # poses along a survey line 0.5-6 m off the surfaces (the vehicle's locality), and
    # scattered ones that jump across the site (the cache's worst case)
    line = np.column_stack(
        [
            np.linspace(2.0, 58.0, 150),
            10.0 + 2.0 * np.sin(np.linspace(0, 6, 150)),
            np.full(150, 17.0),
        ]
    )
    scatter = v[rng.integers(0, len(v), 150)] + rng.normal(0.0, 2.5, (150, 3))
    contacts = 0
    for p in np.vstack([line, scatter]):
        yaw = float(rng.uniform(-np.pi, np.pi))
        d_w, q_w = whole.box_distance(p, yaw, HALF)
        d_t, q_t = tiled.box_distance(p, yaw, HALF)
        assert d_t == d_w  # the same triangles' distances: bit-identical
        if q_w is None:
            contacts += 1
            assert q_t is None
            continue
        # the nearest point may be another of equally near ones (a face parallel to the
        # box's): it lies at the distance found
        body = (q_t - p) @ np.array(
            [[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0, 0, 1.0]]
        )
        assert float(box_gap(body, HALF)[0]) == pytest.approx(d_w, abs=1e-9)
        # never more built than the budget (and one tile beyond it at most)
        assert tiled._built_faces <= 4096 + 1024
    assert 0 < contacts < 150  # both kinds of answer were checked

    pts = np.vstack([line, scatter[:50]])
    dw, nw = whole.nearest_points(pts)
    dt, nt = tiled.nearest_points(pts)
    np.testing.assert_array_equal(dt, dw)
    np.testing.assert_allclose(np.linalg.norm(nt - pts, axis=1), dw, atol=1e-9)


def test_a_working_set_wider_than_the_budget_is_kept_not_rebuilt(rough_site):
    """A vehicle's queries in one step (hull box, safety box, bottom beams) may need more
    tiles than the budget holds where faces are dense: a strict budget rebuilt tiles at
    every query (a pilings world: 5661 builds in 400 s, 80 % of the run's time). Tiles
    used by the last ``recent_queries`` queries stay built; the answers are the same, and
    once the queries move on, what is built falls back to the budget."""
    v, f = rough_site.vertices, rough_site.faces
    places = [
        (np.array([15.0, 12.0, 17.0]), 0.3),  # by a pile
        (np.array([40.0, 27.0, 17.0]), 1.2),  # by the block
        (np.array([5.0, 35.0, 18.0]), 0.0),  # over the seabed
    ]
    kw = dict(tile_faces=1024, budget_faces=2048)
    strict = MeshProximity(v, f, recent_queries=0, **kw)
    kept = MeshProximity(v, f, **kw)
    for _ in range(20):
        for p, yaw in places:
            assert kept.box_distance(p, yaw, HALF)[0] == strict.box_distance(p, yaw, HALF)[0]
        bottom = np.array([[10.0, 30.0, 19.0], [50.0, 5.0, 19.0]])
        np.testing.assert_array_equal(
            kept.nearest_points(bottom)[0], strict.nearest_points(bottom)[0]
        )
    needed = len(kept._built)
    assert kept._built_faces > 2048  # the working set is wider than the budget
    assert kept.builds == needed  # each of its tiles built once
    assert strict.builds > 10 * needed  # rebuilt again and again
    # the queries move on along the site's west edge: the old places' tiles are dropped
    for n in np.linspace(2.0, 58.0, 60):
        kept.box_distance(np.array([n, 2.0, 17.0]), 0.0, HALF)
    recent = {i for i, q in kept._used.items() if q > kept._queries - kept._recent}
    beyond = sum(len(kept.tiles[i]) for i in kept._built if i not in recent)
    assert beyond <= 2048


def test_a_small_mesh_is_one_tile_built_at_once(rough_site):
    box = trimesh.creation.box((1.0, 2.0, 3.0))
    p = MeshProximity(box.vertices, box.faces)
    assert len(p.tiles) == 1 and p.builds == 1
    big = MeshProximity(rough_site.vertices, rough_site.faces, tile_faces=4096, budget_faces=8192)
    assert big.builds == 0  # lazily, when a query needs a tile
    d, _ = big.box_distance(np.array([30.0, 20.0, 17.0]), 0.0, HALF)
    # where four tiles meet
    assert 1.0 < d < 3.5 and 1 <= big.builds <= 4


def test_no_faces_is_far_not_a_contact():
    p = MeshProximity(np.zeros((0, 3)), np.zeros((0, 3), dtype=int))
    d, q = p.box_distance(np.zeros(3), 0.0, HALF)
    assert d == np.inf and q is None
    dist, _ = p.nearest_points(np.ones((2, 3)))
    assert np.all(np.isinf(dist))
