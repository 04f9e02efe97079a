"""Vehicle dynamics: first-order response, limits, current (sim/vehicle.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcover.environment import CurrentConfig
from auvcover.sim.vehicle import Vehicle, VehicleState
from auvcover.vehicle import VehicleConfig

STILL = CurrentConfig(north_mps=0.0, east_mps=0.0, gust_mps=0.0)


DEFAULT = VehicleConfig()


def make(cfg=DEFAULT, current=STILL, seed=0, eta=(0.0, 0.0, 10.0, 0.0)):
    init = VehicleState(np.array(eta, dtype=float), np.zeros(4))
    return Vehicle(cfg, current, np.random.default_rng(seed), init)


def run(v, nu_ref, seconds, dt=0.1):
    out = []
    for i in range(round(seconds / dt)):
        out.append(v.step(np.asarray(nu_ref, float), dt, i * dt))
    return out


def test_first_order_time_constant():
    cfg = VehicleConfig()
    v = make(cfg)
    states = run(v, (0.2, 0.0, 0.0, 0.0), cfg.surge_tau_s)  # small step: no accel limit
    assert states[-1].nu[0] == pytest.approx(0.2 * (1 - math.exp(-1.0)), rel=1e-9)


def test_speed_and_acceleration_limits():
    cfg = VehicleConfig()
    v = make(cfg)
    states = run(v, (5.0, -5.0, 5.0, 5.0), 30.0)
    u = np.array([s.nu for s in states])
    assert np.max(np.abs(u[:, 0])) == pytest.approx(cfg.max_surge_mps, rel=1e-3)
    assert np.max(np.abs(u[:, 1])) == pytest.approx(cfg.max_sway_mps, rel=1e-3)
    assert np.max(np.abs(u[:, 3])) == pytest.approx(math.radians(cfg.max_yaw_rate_degps), rel=1e-3)
    acc = np.abs(np.diff(np.vstack([np.zeros(4), u]), axis=0)) / 0.1
    assert acc[:, :3].max() <= cfg.max_accel_mps2 + 1e-9
    assert acc[:, 3].max() <= math.radians(cfg.max_yaw_accel_degps2) + 1e-9


def test_kinematics_heading_and_surface():
    v = make(eta=(0.0, 0.0, 0.2, math.pi / 2))  # facing east
    states = run(v, (0.5, 0.0, -0.5, 0.0), 20.0)
    eta = states[-1].eta
    assert eta[1] > 5.0 and abs(eta[0]) < 1e-9  # moved east only
    assert eta[2] == 0.0  # cannot fly out of the water
    v = make()
    states = run(v, (0.0, 0.0, 0.0, 0.3), 60.0)
    assert all(-math.pi <= s.eta[3] < math.pi for s in states)


def test_current_drift_and_seeded_gusts():
    cur = CurrentConfig(north_mps=0.1, east_mps=-0.05, gust_mps=0.0)
    v = make(current=cur)
    run(v, (0, 0, 0, 0), 100.0)
    assert v.state.eta[:2] == pytest.approx([10.0, -5.0], abs=1e-9)
    gust = CurrentConfig(north_mps=0.0, east_mps=0.0, gust_mps=0.03, gust_period_s=60.0)
    a, b, c = make(current=gust, seed=1), make(current=gust, seed=1), make(current=gust, seed=2)
    ts = np.arange(0.0, 600.0, 1.0)
    ca = np.array([a.current.at(t) for t in ts])
    assert np.array_equal(ca, np.array([b.current.at(t) for t in ts]))
    assert not np.array_equal(ca, np.array([c.current.at(t) for t in ts]))
    assert np.abs(ca[:, :2]).max() <= 0.03 + 1e-12
    assert np.abs(ca[:, :2]).max() > 0.025  # it does vary, over its full amplitude
    # slowly varying: no jump above amplitude · 2π / (0.7 T) per second
    assert np.abs(np.diff(ca[:, :2], axis=0)).max() < 0.03 * 2 * math.pi / (0.7 * 60.0)
