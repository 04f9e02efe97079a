"""OctoMap local map: motion correction, outlier rejection, locality, exact queries."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import octomap
import pytest
import trimesh

from auvcover.mapping import LocalMap, MappingConfig
from auvcover.sensors import SonarConfig
from auvcover.sim.sonar import Sonar
from auvcover.sim.world import World


def wall_world(x_face=5.0, length=400.0):
    box = trimesh.creation.box((1.0, length, 40.0))
    box.apply_translation((x_face + 0.5, 0.0, 0.0))
    return World.from_mesh(box)


def drive(world, lmap, sonar, pose_at, seconds, dt=0.1, t0=0.0, on_batch=None):
    """Fire the sonar along a scripted trajectory ``pose_at(t) -> (4,)`` into ``lmap``."""
    n = round(seconds / dt)
    for i in range(n):
        t = t0 + i * dt
        p0, p1 = pose_at(t), pose_at(t + dt)
        b = sonar.step(t, dt, p0, p1, p0, p1)
        if on_batch is not None:
            on_batch(b)
        lmap.insert(b)
    lmap.flush()


def test_moving_wall_straight_with_per_beam_poses_smeared_without():
    """Rotating at 10°/s and moving 0.5 m/s while one 180° sweep goes in as one piece.

    A line beam (no cone) isolates the motion effect from the cone's oblique shortening."""
    world = wall_world(6.0)
    sc = SonarConfig(
        range_noise_m=0.0, outlier_prob=0.0, dropout_prob=0.0, beam_width_deg=0.0, rays_per_beam=1
    )

    def pose_at(t):
        return np.array([0.5 * t * 0.2, 0.5 * t, 0.0, math.radians(-20.0 + 10.0 * t)])

    rms = {}
    for per_beam in (True, False):
        mc = MappingConfig(subsector_deg=180.0, per_beam_pose=per_beam)
        lmap = LocalMap(mc, sc.max_range_m)
        drive(world, lmap, Sonar(sc, world, np.random.default_rng(0)), pose_at, 4.0)
        pts = lmap.occupied_points()
        assert len(pts) > 30
        # distance of the mapped cells to the true wall face x = 6
        rms[per_beam] = float(np.sqrt(np.mean((pts[:, 0] - 6.0) ** 2)))
    assert rms[True] < 0.12  # within a 0.2 m cell
    assert rms[False] > 0.6  # the uncorrected sweep is smeared
    assert rms[False] > 5 * rms[True]


def test_reobservation_rejects_injected_outliers():
    world = wall_world(8.0)
    noisy = SonarConfig(range_noise_m=0.02, outlier_prob=0.15, dropout_prob=0.0)
    sonar = Sonar(noisy, world, np.random.default_rng(4))
    lmap = LocalMap(MappingConfig(), noisy.max_range_m)
    injected: set[tuple[int, int, int]] = set()
    pose = np.array([0.0, 0.0, 0.0, 0.0])

    def record(b):
        # an outlier is a return well short of the wall's first return (the cone's edge
        # nearest the normal); remember the cell it ends in
        half = math.radians(noisy.beam_width_deg / 2)
        geo = (8.0 - noisy.mount_x_m) / np.cos(np.maximum(np.abs(b.bearing_rad) - half, 0.0))
        bad = np.isfinite(b.range_m) & (b.range_m < geo - 0.5)
        for r, br in zip(b.range_m[bad], b.bearing_rad[bad], strict=True):
            end = np.array([noisy.mount_x_m + r * math.cos(br), r * math.sin(br), noisy.mount_z_m])
            injected.add(tuple(np.floor(end / 0.2).astype(int)))

    drive(world, lmap, sonar, lambda t: pose, 40.0, on_batch=record)
    sonar.cfg = dataclasses.replace(noisy, outlier_prob=0.0)  # keep looking, no new outliers
    drive(world, lmap, sonar, lambda t: pose, 12.0, t0=40.0)
    assert len(injected) > 100
    centres = (np.array(sorted(injected)) + 0.5) * 0.2
    survived = (lmap.tree.getLabels(centres) == 1).mean()
    assert survived <= 0.10
    # the wall itself stays mapped
    wall_pts = lmap.occupied_points()
    assert (np.abs(wall_pts[:, 0] - 8.0) < 0.3).sum() > 50


def test_cached_query_equals_tree():
    """The incremental index answers exactly what asking the tree about every cell would."""
    world = wall_world(5.0)
    box2 = trimesh.creation.box((20.0, 1.0, 40.0))
    box2.apply_translation((0.0, 4.5, 0.0))
    world = World.from_mesh(trimesh.util.concatenate([world.mesh, box2]))
    sc = SonarConfig(outlier_prob=0.1, dropout_prob=0.05)
    sonar = Sonar(sc, world, np.random.default_rng(7))
    lmap = LocalMap(MappingConfig(), sc.max_range_m)
    lo, hi = np.array([-3.0, -3.0, -1.5]), np.array([8.0, 8.0, 1.5])
    rng = np.random.default_rng(1)
    pose = np.array([0.0, 0.0, 0.0, 0.0])
    for step in range(400):
        new = pose + np.array([0.02, -0.01, 0.0, 0.02]) * rng.normal(size=4)
        b = sonar.step(step * 0.1, 0.1, pose, new, pose, new)
        lmap.insert(b)
        pose = new
        if step % 3 == 0:
            pts, _ = lmap.cells_in_box(pose, lo, hi)
            n = lmap._n
            c = lmap._centres[:n]
            psi = pose[3]
            rt = np.array(
                [[math.cos(psi), -math.sin(psi), 0], [math.sin(psi), math.cos(psi), 0], [0, 0, 1]]
            )
            body = (c - pose[:3]) @ rt
            inb = ((body >= lo) & (body <= hi)).all(axis=1)
            truth = body[inb & (lmap.tree.getLabels(c) == 1)]
            assert len(pts) == len(truth)
            assert np.allclose(np.sort(pts, axis=0), np.sort(truth, axis=0))
    assert len(pts) > 20


def test_memory_bounded_along_a_long_wall(tmp_path):
    world = wall_world(5.0, length=2000.0)
    sc = SonarConfig()
    sonar = Sonar(sc, world, np.random.default_rng(0))
    mc = MappingConfig(local_radius_m=20.0, window_s=30.0)
    lmap = LocalMap(mc, sc.max_range_m)
    sizes = []

    def pose_at(t):
        return np.array([0.0, 1.0 * t, 0.0, 0.0])

    for k in range(40):
        drive(world, lmap, sonar, pose_at, 10.0, t0=10.0 * k)
        sizes.append(lmap.stats())
    cand = np.array([s["candidates"] for s in sizes])
    nodes = np.array([s["tree_nodes"] for s in sizes])
    assert sizes[-1]["tree_swaps"] == 6  # 400 s: a fresh tree every 30 s, swapped 30 s later
    # the index keeps ~2·(radius + prune distance) m of wall, 0.2 m cells, a few layers
    assert cand.max() < 2 * (mc.local_radius_m + mc.prune_distance_m) / 0.2 * 6
    # nothing grows along the 400 m: the second half peaks no higher than the first
    assert cand[20:].max() <= 1.1 * cand[:20].max()
    assert nodes[20:].max() <= 1.1 * nodes[:20].max()
    far = np.abs(lmap.occupied_points()[:, 1] - 400.0).max()
    assert far < mc.local_radius_m + mc.prune_distance_m
    # export: a .bt the OctoMap tools read back with the same occupied cells
    path = tmp_path / "map.bt"
    lmap.write_bt(path)
    back = octomap.OcTree(str(path).encode())
    occ = lmap.occupied_points()
    assert back.getResolution() == pytest.approx(0.2)
    assert (back.getLabels(occ) == 1).all()


def test_reset_and_multibeam_ping():
    world = wall_world(5.0)
    sc = SonarConfig(model="multibeam", range_noise_m=0.0, outlier_prob=0.0, dropout_prob=0.0)
    sonar = Sonar(sc, world, np.random.default_rng(0))
    lmap = LocalMap(MappingConfig(), sc.max_range_m)
    p = np.zeros(4)
    lmap.insert(sonar.step(0.0, 0.1, p, p, p, p))
    assert lmap.beams_inserted == 101  # a whole ping goes in at once
    assert (
        lmap.subsectors_inserted == math.ceil(180.0 / 10.0) + 1 - 1
        or lmap.subsectors_inserted >= 17
    )
    assert len(lmap.occupied_points()) > 20
    lmap.reset()
    assert len(lmap.occupied_points()) == 0 and lmap.stats()["tree_nodes"] <= 1


@pytest.mark.parametrize("free_range_m, cleared", [(None, True), (5.0, False)])
def test_misses_clear_free_space_only_to_the_free_range(free_range_m, cleared):
    # a wall 8 m ahead is mapped, then removed: the misses along the same beams clear its
    # cells when they run to the full 20 m, and leave them when they stop at 5 m
    sc = SonarConfig(range_noise_m=0.0, outlier_prob=0.0, dropout_prob=0.0)
    lmap = LocalMap(MappingConfig(), sc.max_range_m, free_range_m=free_range_m)
    assert lmap.free_range == (sc.max_range_m if free_range_m is None else free_range_m)

    def still(t):
        return np.zeros(4)

    drive(None, lmap, Sonar(sc, wall_world(8.0), np.random.default_rng(0)), still, 8.0)
    seen = len(lmap.occupied_points())
    assert seen > 20
    gone = wall_world(-60.0)  # out of range behind the sonar: every forward beam misses
    drive(None, lmap, Sonar(sc, gone, np.random.default_rng(1)), still, 40.0, t0=8.0)
    left = len(lmap.occupied_points())
    if cleared:
        assert left < 0.2 * seen
    else:
        assert left == seen


@pytest.mark.parametrize("rolling, swaps", [(True, 2), (False, 0)])
def test_a_map_not_rolled_keeps_one_tree(rolling, swaps):
    world = wall_world(5.0, length=400.0)
    sc = SonarConfig()
    sonar = Sonar(sc, world, np.random.default_rng(0))
    lmap = LocalMap(MappingConfig(window_s=30.0), sc.max_range_m, rolling=rolling)
    drive(world, lmap, sonar, lambda t: np.array([0.0, 0.5 * t, 0.0, 0.0]), 150.0)
    assert lmap.stats()["tree_swaps"] == swaps
    assert len(lmap.occupied_points()) > 50
