"""The safety watch counts each contact episode once (issue 4: near-miss and collision events)."""

from __future__ import annotations

import numpy as np

from auvcover.mission.schema import Mission
from auvcover.sim.runner import _Safety


class _ScriptedWorld:
    """A world whose clearance follows a script, one value per call."""

    def __init__(self, clearances: list[float]):
        self.values = list(clearances)

    def clearance(self, eta, size):  # noqa: ARG002 - the script ignores the pose
        return self.values.pop(0) if len(self.values) > 1 else self.values[0]


def test_each_episode_counts_once():
    m = Mission(origin=np.zeros(3))
    margin = m.vehicle.safety_margin_m
    back = m.executor.back_off_s
    # episode 1: a near miss only; then clear; episode 2: near miss that becomes a collision
    # and stays in contact for three checks
    script = [margin - 0.1, margin + 1.0, margin - 0.1, -0.1, -0.2, -0.3]
    times = [0.0, back + 0.1, back + 0.2, back + 0.3, back + 0.4, back + 0.5]
    world = _ScriptedWorld(script)
    safety = _Safety(m, world)
    safety._gradient = lambda eta: np.array([-1.0, 0.0, 0.0])  # no extra clearance calls
    events: list = []
    for t in times:
        safety.check(t, np.zeros(4), 0.3, 0.0, events)
    kinds = [k for k, _ in events]
    assert safety.near_misses == 2
    assert safety.collisions == 1
    assert kinds == ["near_miss", "near_miss", "collision"]
    assert safety.min_clearance == -0.3


def test_back_off_is_renewed_while_still_inside_the_margin():
    # the pool, seed 14: after one back-off the hull was still in contact, the follower
    # took over again and drove the hull through the wall (clearance down to −0.5 m)
    m = Mission(origin=np.zeros(3))
    back = m.executor.back_off_s
    margin = m.vehicle.safety_margin_m
    world = _ScriptedWorld([margin - 0.1, -0.05, -0.02, 0.5 * margin, margin + 0.5])
    safety = _Safety(m, world)
    dirs = iter([np.array([-1.0, 0.0, 0.0]), np.array([0.0, -1.0, 0.0])])
    safety._gradient = lambda eta: next(dirs)
    events: list = []
    eta = np.zeros(4)  # heading north: body x = north, y = east
    safety.check(0.0, eta, 0.3, 0.0, events)
    assert np.allclose(safety.override(0.5, eta), [-m.vehicle.transit_speed_mps, 0, 0, 0])
    safety.check(0.5 * back, eta, 0.0, 0.0, events)  # worse, within the first back-off
    assert safety.back_until == back
    safety.check(back + 0.1, eta, 0.0, 0.0, events)  # still in contact after it: renewed
    assert safety.back_until == back + 0.1 + back
    assert np.allclose(safety.override(back + 0.2, eta), [0, -m.vehicle.transit_speed_mps, 0, 0])
    # clear of the structure but inside the margin after it: the follower takes over
    safety.check(2.0 * back + 0.2, eta, 0.0, 0.0, events)
    assert safety.in_contact and safety.override(2.0 * back + 0.2, eta) is None
    safety.check(2.0 * back + 0.3, eta, 0.0, 0.0, events)  # outside the margin: episode over
    assert not safety.in_contact
    assert [k for k, _ in events] == ["near_miss", "collision"] and safety.collisions == 1
