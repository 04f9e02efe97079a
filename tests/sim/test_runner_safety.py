"""The scoring watch counts each contact episode once (issue 4: near-miss and collision events).

It only scores: nothing it measures reaches the vehicle (tests/sim/test_no_oracle.py).
"""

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
    back = 1.0
    # episode 1: a near miss only; then clear; episode 2: near miss that becomes a collision
    # and stays in contact for three checks
    script = [margin - 0.1, margin + 1.0, margin - 0.1, -0.1, -0.2, -0.3]
    times = [0.0, back + 0.1, back + 0.2, back + 0.3, back + 0.4, back + 0.5]
    world = _ScriptedWorld(script)
    safety = _Safety(m, world)
    events: list = []
    for t in times:
        safety.check(t, np.zeros(4), 0.3, 0.0, events)
    kinds = [k for k, _ in events]
    assert safety.near_misses == 2
    assert safety.collisions == 1
    assert kinds == ["near_miss", "near_miss", "collision"]
    assert safety.min_clearance == -0.3


def test_the_watch_has_no_way_to_act():
    # the true-clearance back-off (an oracle) is gone: the watch offers no override
    safety = _Safety(Mission(origin=np.zeros(3)), _ScriptedWorld([-0.2]))
    events: list = []
    safety.check(0.0, np.zeros(4), 0.3, 0.0, events)
    assert safety.collisions == 1
    assert not hasattr(safety, "override") and not hasattr(safety, "back_dir")
