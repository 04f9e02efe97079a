"""Scanning sonar against known geometry (sim/sonar.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from auvcover.sensors import SonarConfig
from auvcover.sim.sonar import Sonar
from auvcover.sim.world import World

CLEAN = dict(range_noise_m=0.0, outlier_prob=0.0, dropout_prob=0.0)


def wall(x_face=5.0):
    box = trimesh.creation.box((1.0, 200.0, 200.0))
    box.apply_translation((x_face + 0.5, 0.0, 0.0))
    return World.from_mesh(box)


def sweep(sonar, seconds, pose=None, pose1=None, dt=0.1):
    pose = np.zeros(4) if pose is None else pose
    pose1 = pose if pose1 is None else pose1
    batches = []
    n = round(seconds / dt)
    for i in range(n):
        f0, f1 = i / n, (i + 1) / n
        p0 = pose + f0 * (pose1 - pose)
        p1 = pose + f1 * (pose1 - pose)
        batches.append(sonar.step(i * dt, dt, p0, p1, p0, p1))
    cat = {
        k: np.concatenate([getattr(b, k) for b in batches]) for k in ("t", "bearing_rad", "range_m")
    }
    cat["true_pose"] = np.concatenate([b.true_pose for b in batches])
    return cat


def test_scan_pattern_and_stamping():
    cfg = SonarConfig(**CLEAN)
    s = Sonar(cfg, wall(), np.random.default_rng(0))
    out = sweep(s, 8.0)
    assert len(out["t"]) == 200  # 100 steps per 4 s sweep, 25 beams/s
    assert np.allclose(np.diff(out["t"]), 0.04)
    b = np.degrees(out["bearing_rad"])
    assert b.min() == pytest.approx(-90.0) and b.max() == pytest.approx(90.0)
    steps = np.abs(np.diff(b))
    assert np.allclose(steps[steps > 0], 1.8)
    assert np.sum(np.diff(np.sign(np.diff(b))) != 0) == 1  # one sweep out, one back
    assert b[0] == pytest.approx(-90.0) and b[100] == pytest.approx(90.0)
    # per-beam poses: vehicle moving 1 m/s north over the run, interpolated per beam
    s2 = Sonar(cfg, wall(), np.random.default_rng(0))
    out2 = sweep(s2, 2.0, np.zeros(4), np.array([2.0, 0.0, 0.0, 0.0]))
    assert np.allclose(out2["true_pose"][:, 0], out2["t"] * 1.0)


def test_known_wall_within_noise():
    cfg = SonarConfig(
        range_noise_m=0.05, outlier_prob=0.0, dropout_prob=0.0, beam_width_deg=0.0, rays_per_beam=1
    )
    s = Sonar(cfg, wall(5.0), np.random.default_rng(1))
    out = sweep(s, 40.0)
    sensor_d = 5.0 - cfg.mount_x_m
    geo = sensor_d / np.cos(out["bearing_rad"])
    ok = np.abs(out["bearing_rad"]) < math.radians(60)
    err = out["range_m"][ok] - geo[ok]
    assert np.isfinite(err).all()
    assert err.std() == pytest.approx(0.05, rel=0.1)
    assert abs(err.mean()) < 3 * 0.05 / math.sqrt(err.size)


def test_oblique_incidence_cone_spread():
    cfg = SonarConfig(**CLEAN, beam_width_deg=6.0, rays_per_beam=5)
    s = Sonar(cfg, wall(5.0), np.random.default_rng(0))
    out = sweep(s, 4.0)
    th = np.abs(out["bearing_rad"])
    half = math.radians(3.0)
    dsens = 5.0 - cfg.mount_x_m
    sel = (th > half) & (th < math.radians(70))
    # the first return comes from the cone edge nearest the normal: d / cos(θ - half)
    expect = dsens / np.cos(th[sel] - half)
    assert np.allclose(out["range_m"][sel], expect, atol=2e-4)
    axial = dsens / np.cos(th[sel])
    spread = axial - out["range_m"][sel]
    i60 = np.argmin(np.abs(th[sel] - math.radians(60)))
    assert abs(th[sel][i60] - math.radians(60)) < math.radians(1.0)
    assert spread[i60] > 0.5  # ~0.6 m shorter at 60° incidence with a 6° cone
    assert (np.diff(spread[np.argsort(th[sel])]) > -1e-4).all()  # grows with incidence
    ahead = th < 1e-9
    assert ahead.any() and np.allclose(out["range_m"][ahead], dsens, atol=2e-4)


def test_outliers_dropouts_and_blanking():
    cfg = SonarConfig(
        range_noise_m=0.0, outlier_prob=0.1, dropout_prob=0.1, beam_width_deg=0.0, rays_per_beam=1
    )
    s = Sonar(cfg, wall(5.0), np.random.default_rng(2))
    out = sweep(s, 200.0)
    ok = np.abs(out["bearing_rad"]) < math.radians(60)
    r = out["range_m"][ok]
    geo = (5.0 - cfg.mount_x_m) / np.cos(out["bearing_rad"][ok])
    drop = np.isnan(r).mean()
    outl = (np.abs(r - geo) > 1e-3)[~np.isnan(r)].mean()
    assert drop == pytest.approx(0.1, abs=0.015)
    assert outl == pytest.approx(0.1, abs=0.015)
    assert np.nanmin(r) >= cfg.min_range_m
    assert (r[~np.isnan(r)] <= geo[~np.isnan(r)] + 1e-6).all()  # spurious echoes come first
    close = Sonar(SonarConfig(**CLEAN, min_range_m=1.0), wall(1.2), np.random.default_rng(0))
    near = sweep(close, 4.0)
    ahead = np.abs(near["bearing_rad"]) < math.radians(40)  # 0.7 m / cos < 1 m from the head
    assert np.isnan(near["range_m"][ahead]).all()
    assert np.isfinite(near["range_m"][np.abs(near["bearing_rad"]) > math.radians(50)]).any()


def test_multibeam_and_vertical_plane():
    cfg = SonarConfig(**CLEAN, model="multibeam", multibeam_period_s=0.5, plane="vertical")
    floor = trimesh.creation.box((200.0, 200.0, 1.0))
    floor.apply_translation((0.0, 0.0, 13.5))  # seabed at depth 13
    s = Sonar(cfg, World.from_mesh(floor), np.random.default_rng(0))
    out = sweep(s, 2.0, np.array([0.0, 0.0, 10.0, 0.3]))
    assert len(out["t"]) == 4 * 101 and len(np.unique(out["t"])) == 4
    down = np.isclose(out["bearing_rad"], math.pi / 2)
    assert np.allclose(out["range_m"][down], 3.0 - cfg.mount_z_m, atol=1e-4)
    up = out["bearing_rad"] < 0
    assert np.isnan(out["range_m"][up]).all()
    s.set_plane("horizontal")
    assert np.isnan(s.step(10.0, 0.5, *[np.array([0.0, 0.0, 10.0, 0.3])] * 4).range_m).all()
