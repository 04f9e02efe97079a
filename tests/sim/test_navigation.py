"""Dead-reckoning drift statistics against the configured noise (sim/navigation.py)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from auvcover.sensors import NavigationConfig
from auvcover.sim.navigation import Navigation
from auvcover.sim.vehicle import VehicleState

QUIET = NavigationConfig(
    heading_noise_deg=0.0,
    heading_bias_deg=0.0,
    dvl_noise_mps=0.0,
    dvl_scale_error=0.0,
    dvl_dropout_prob=0.0,
    depth_noise_m=0.0,
)


def straight_north(cfg, seed, steps, speed=1.0, depth=20.0, dt=0.1):
    """Vehicle at constant speed north; returns true and estimated final poses."""
    nav = Navigation(cfg, np.random.default_rng(seed), np.array([0.0, 0.0, depth, 0.0]))
    gv = np.array([speed, 0.0, 0.0])
    for i in range(1, steps + 1):
        true = VehicleState(np.array([speed * dt * i, 0.0, depth, 0.0]), np.array([speed, 0, 0, 0]))
        nav.step(true, gv, dt, i * dt)
    return true.eta, nav


@pytest.mark.parametrize("dist", [100.0, 400.0])
def test_bias_and_scale_drift_grow_with_distance(dist):
    cfg = dataclasses.replace(QUIET, heading_bias_deg=0.3, dvl_scale_error=0.002)
    true, nav = straight_north(cfg, 0, round(dist / 0.1))
    b = math.radians(0.3)
    assert nav.eta[1] - true[1] == pytest.approx(dist * 1.002 * math.sin(b), rel=1e-6)
    assert nav.eta[0] - true[0] == pytest.approx(dist * (1.002 * math.cos(b) - 1.0), rel=1e-6)
    assert nav.eta[3] == pytest.approx(b)


def test_random_walk_matches_configured_noise():
    sig_psi, sig_v, steps, dt = 0.5, 0.02, 400, 0.1
    cfg = dataclasses.replace(
        QUIET, heading_noise_deg=sig_psi, dvl_noise_mps=sig_v, depth_noise_m=0.05
    )
    err, dz = [], []
    for seed in range(150):
        true, nav = straight_north(cfg, seed, steps)
        err.append(nav.eta[:2] - true[:2])
        dz.append(nav.eta[2] - true[2])
    err = np.array(err)
    walk_v = sig_v * dt * math.sqrt(steps)
    walk_psi = 1.0 * dt * math.radians(sig_psi) * math.sqrt(steps)
    assert err[:, 0].std() == pytest.approx(walk_v, rel=0.15)  # along track: DVL noise
    assert err[:, 1].std() == pytest.approx(math.hypot(walk_v, walk_psi), rel=0.15)
    assert abs(err[:, 0].mean()) < 4 * walk_v / math.sqrt(len(err))
    assert np.std(dz) == pytest.approx(0.05, rel=0.15)  # depth: absolute, no drift


def test_dvl_dropout_rate_and_hold():
    cfg = NavigationConfig(
        dvl_dropout_prob=0.2,
        dvl_noise_mps=0.0,
        heading_noise_deg=0.0,
        heading_bias_deg=0.0,
        dvl_scale_error=0.0,
    )
    nav = Navigation(cfg, np.random.default_rng(3), np.array([0.0, 0.0, 20.0, 0.0]))
    drops = 0
    for i in range(1, 5001):
        true = VehicleState(np.array([0.1 * i, 0.0, 20.0, 0.0]), np.array([1.0, 0, 0, 0]))
        nav.step(true, np.array([1.0, 0.0, 0.0]), 0.1, 0.1 * i)
        drops += not nav.dvl_valid
    assert drops / 5000 == pytest.approx(0.2, abs=0.02)
    assert nav.eta[0] == pytest.approx(500.0, abs=1e-6)  # held samples: constant speed exact


def test_gps_only_at_surface_fixes_averaged_and_drift_corrected():
    # the start weighs as one fix (initial std = the GPS noise)
    cfg = NavigationConfig(
        heading_bias_deg=2.0, gps_noise_m=1.5, gps_period_s=1.0, initial_position_std_m=1.5
    )
    _, deep = straight_north(cfg, 0, 3000)
    assert deep.gps_fixes == 0
    # holding station at the surface for 30 s: 30 fixes averaged with the (exact) start
    errs = []
    for seed in range(200):
        nav = Navigation(cfg, np.random.default_rng(seed), np.zeros(4))
        true = VehicleState(np.array([0.0, 0.0, 0.2, 0.0]), np.zeros(4))
        for i in range(1, 301):
            nav.step(true, np.zeros(3), 0.1, 0.1 * i)
        assert nav.gps_fixes == 30
        errs.append(nav.eta[:2])
    # the error is the mean of 30 fix noises over 31 weights: 1.5·√30/31 = 0.265 m
    assert np.array(errs).std(axis=0) == pytest.approx([1.5 * math.sqrt(30) / 31] * 2, rel=0.15)
    # after 100 m dead-reckoned with a 6° heading bias (10.5 m cross-track), one fix at the
    # surface corrects nearly all of it: what is left is about one fix's noise
    biased = NavigationConfig(heading_bias_deg=6.0, gps_noise_m=1.5, gps_period_s=1.0)
    before, after = [], []
    for seed in range(40):
        end, nav = straight_north(biased, seed, 1000)
        before.append(np.hypot(*(nav.eta[:2] - end[:2])))
        surf = VehicleState(np.array([end[0], end[1], 0.2, 0.0]), np.zeros(4))
        nav.step(surf, np.zeros(3), 0.1, 200.0)
        assert nav.gps_fixes == 1
        after.append(np.hypot(*(nav.eta[:2] - end[:2])))
    assert np.mean(before) > 10.0
    # Rayleigh mean of one fix's radial error: 1.5·sqrt(π/2) = 1.88 m
    assert np.mean(after) == pytest.approx(1.5 * math.sqrt(math.pi / 2), rel=0.2)
