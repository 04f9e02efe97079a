"""The scoring monitor counts each contact episode once (issue 4: near-miss and collision
events), and the legacy back-off it triggers renews itself while still in contact."""

from __future__ import annotations

import numpy as np

from auvcover.mission.schema import Mission
from auvcover.online.backoff import LegacyBackoff
from auvcover.sim.scoring import ClearanceMonitor


class _ScriptedWorld:
    """A world whose clearance follows a script, one value per call."""

    def __init__(self, clearances: list[float]):
        self.values = list(clearances)

    def clearance(self, eta, size):  # noqa: ARG002 - the script ignores the pose
        return self.values.pop(0) if len(self.values) > 1 else self.values[0]


def _pair(m: Mission, world) -> tuple[ClearanceMonitor, LegacyBackoff]:
    v = m.vehicle
    size = (v.length_m, v.width_m, v.height_m)
    backoff = LegacyBackoff(world, size, v.transit_speed_mps, m.executor.back_off_s)
    return ClearanceMonitor(v, m.current, world), backoff


def _check(monitor, backoff, t, eta, speed, events):
    """What the loop's scoring stage does."""
    outcome = monitor.check(t, eta, speed, 0.0, events, backoff.active(t))
    backoff.react(t, eta, outcome)
    return outcome


def test_each_episode_counts_once():
    m = Mission(origin=np.zeros(3))
    margin = m.vehicle.safety_margin_m
    back = m.executor.back_off_s
    # episode 1: a near miss only; then clear; episode 2: near miss that becomes a collision
    # and stays in contact for three checks
    script = [margin - 0.1, margin + 1.0, margin - 0.1, -0.1, -0.2, -0.3]
    times = [0.0, back + 0.1, back + 0.2, back + 0.3, back + 0.4, back + 0.5]
    world = _ScriptedWorld(script)
    monitor, backoff = _pair(m, world)
    backoff._gradient = lambda eta: np.array([-1.0, 0.0, 0.0])  # no extra clearance calls
    events: list = []
    outcomes = [_check(monitor, backoff, t, np.zeros(4), 0.3, events) for t in times]
    kinds = [k for k, _ in events]
    assert monitor.near_misses == 2
    assert monitor.collisions == 1
    assert kinds == ["near_miss", "near_miss", "collision"]
    assert monitor.min_clearance == -0.3
    assert outcomes == ["contact", None, "contact", "touching", "touching", "touching"]


def test_monitor_alone_ends_an_episode_when_clear_of_the_margin():
    # without a back-off holding it, an episode ends at the first check above the margin
    m = Mission(origin=np.zeros(3))
    margin = m.vehicle.safety_margin_m
    world = _ScriptedWorld([margin - 0.1, margin + 0.1, margin - 0.1])
    monitor = ClearanceMonitor(m.vehicle, m.current, world)
    events: list = []
    for t in (0.0, 0.1, 0.2):
        monitor.check(t, np.zeros(4), 0.0, 0.0, events)
    assert monitor.near_misses == 2 and [k for k, _ in events] == ["near_miss", "near_miss"]


def test_back_off_is_renewed_while_still_inside_the_margin():
    # the pool, seed 14: after one back-off the hull was still in contact, the follower
    # took over again and drove the hull through the wall (clearance down to −0.5 m)
    m = Mission(origin=np.zeros(3))
    back = m.executor.back_off_s
    margin = m.vehicle.safety_margin_m
    world = _ScriptedWorld([margin - 0.1, -0.05, -0.02, 0.5 * margin, margin + 0.5])
    monitor, backoff = _pair(m, world)
    dirs = iter([np.array([-1.0, 0.0, 0.0]), np.array([0.0, -1.0, 0.0])])
    backoff._gradient = lambda eta: next(dirs)
    events: list = []
    eta = np.zeros(4)  # heading north: body x = north, y = east
    nu = np.array([0.1, 0.2, 0.0, 0.0])  # the executor's setpoint
    _check(monitor, backoff, 0.0, eta, 0.3, events)
    assert np.allclose(backoff(0.5, nu, eta), [-m.vehicle.transit_speed_mps, 0, 0, 0])
    _check(monitor, backoff, 0.5 * back, eta, 0.0, events)  # worse, within the first back-off
    assert backoff.back_until == back
    _check(monitor, backoff, back + 0.1, eta, 0.0, events)  # still in contact after it: renewed
    assert backoff.back_until == back + 0.1 + back
    assert np.allclose(backoff(back + 0.2, nu, eta), [0, -m.vehicle.transit_speed_mps, 0, 0])
    # clear of the structure but inside the margin after it: the follower takes over
    _check(monitor, backoff, 2.0 * back + 0.2, eta, 0.0, events)
    assert monitor.in_contact and backoff(2.0 * back + 0.2, nu, eta) is nu
    _check(monitor, backoff, 2.0 * back + 0.3, eta, 0.0, events)  # outside the margin: over
    assert not monitor.in_contact
    assert [k for k, _ in events] == ["near_miss", "collision"] and monitor.collisions == 1
