"""No oracle (issue 13): what the vehicle commands does not depend on the true clearance.

The mission flies over a world that differs from everything the vehicle knows (the prior
shifted 1.5 m north and 1 m west, the local map reset at each approach), once as usual and once
with the simulator's true clearance and true following distance replaced by NaN. The velocity
setpoints sent to the vehicle must be identical, step for step: the true world is for scoring.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from auvcover import online
from auvcover.mission.schema import apply_overrides, load_mission
from auvcover.sim.vehicle import Vehicle
from auvcover.sim.world import World

REPO = Path(__file__).resolve().parents[2]


def _commands(monkeypatch, *, blind_scoring: bool) -> tuple[np.ndarray, object]:
    m = load_mission(REPO / "missions" / "pier.yaml")
    m, _ = apply_overrides(
        m, ["world.prior.offset_n_m=1.5", "world.prior.offset_e_m=-1.0", "seed=3"]
    )
    sent: list[np.ndarray] = []
    real_step = Vehicle.step

    def step(self, nu_ref, dt, t):
        sent.append(np.array(nu_ref, dtype=float))
        return real_step(self, nu_ref, dt, t)

    with monkeypatch.context() as mp:
        mp.setattr(Vehicle, "step", step)
        if blind_scoring:
            mp.setattr(World, "clearance", lambda self, eta, size: float("nan"))
            mp.setattr(World, "following_distance", lambda self, eta, plane, r: float("nan"))
        res = online.run(m, None, duration_s=150.0)
    return np.array(sent), res


def test_commands_do_not_depend_on_the_true_clearance(monkeypatch):
    scored, res_scored = _commands(monkeypatch, blind_scoring=False)
    blind, res_blind = _commands(monkeypatch, blind_scoring=True)
    assert len(scored) == len(blind) == 1500
    assert np.array_equal(scored, blind)
    # the scoring itself did see the world in the first run and nothing in the second
    assert res_scored.follow_samples > 100 and np.isfinite(res_scored.rms_true_error_m)
    assert np.isnan(res_blind.rms_true_error_m)
    # and the vehicle really flew: it moved and followed
    assert np.abs(scored[:, 1]).max() > 0.2
