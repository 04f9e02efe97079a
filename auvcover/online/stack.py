"""The on-line stack: what runs on the vehicle (paper §6.1). The task executor (behaviours,
followers, low-level merge), the local map and the profile estimator, fed with navigation
estimates and sonar beams only: the seam a real vehicle (or a recorded log) plugs into.

It imports nothing of the simulator: the beams come as :class:`~auvcover.sensors.SonarBatch`,
the navigation as (4,) poses, and the prior as the mission's plan.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..estimation import ProfileEstimator
from ..mapping import LocalMap
from ..mission.executor import Executor, make_executor
from ..mission.schema import Mission
from ..sensors import SonarBatch

__all__ = ["OnlineStack"]


class OnlineStack:
    """Executor, local map and profile estimator of one mission.

    Parameters
    ----------
    mission : validated mission (its plan, ``executor``, ``control``, ``mapping``,
        ``estimation``, ``vehicle`` and ``sonar`` sections).

    Attributes
    ----------
    executor : the task executor (state, behaviour, loop, errors, events).
    local_map : the OctoMap local map.
    estimator : the regions' profile estimator.
    estimates : region name → latest :class:`~auvcover.estimation.ProfileEstimate`.
    """

    def __init__(self, mission: Mission):
        self.executor: Executor = make_executor(mission)
        self.local_map = LocalMap(mission.mapping, max_range_m=mission.sonar.max_range_m)
        self.estimator = ProfileEstimator(
            self.executor.plane, mission.offset_m, mission.vehicle, mission.estimation
        )
        self.estimates: dict[str, Any] = {}
        self._est_period = mission.estimation.update_period_s
        #: time of the next profile estimate [s]
        self.next_est = 0.0

    @property
    def reset_due(self) -> bool:
        """The executor asked for an empty map (a new loop or approach): insert the beams
        fired before it, then call :meth:`reset_map`."""
        return self.executor.reset_map

    def reset_map(self) -> None:
        """Forget the map and the estimates."""
        self.local_map.reset()
        self.estimates = {}
        self.executor.reset_map = False

    def command(self, t: float, dt: float, est_eta: np.ndarray) -> np.ndarray:
        """Executor stage: (4,) body velocity setpoint u, v, w [m/s], r [rad/s] for the step
        [t, t + dt) from the navigation estimate ``est_eta`` (4,) and the latest estimates."""
        return self.executor.step(t, dt, est_eta, self.estimates)

    def sense(self, batch: SonarBatch) -> None:
        """Map stage: insert beams (each placed with its own estimated pose)."""
        self.local_map.insert(batch)

    def estimation_due(self, t: float) -> bool:
        """The profiles are due for re-estimation at ``t`` (every
        ``estimation.update_period_s``): insert the beams fired before it, then call
        :meth:`estimate`."""
        return t >= self.next_est - 1e-9

    def estimate(self, t: float, est_eta: np.ndarray) -> dict[str, Any]:
        """Estimation stage: re-estimate the regions' profiles from the map at ``t``."""
        self.next_est += self._est_period
        self.estimates = self.estimator.update(self.local_map, est_eta, t)
        return self.estimates

    def end_step(self, t1: float, dt: float) -> None:
        """After the step ending at ``t1``: abort on the mission timeout (with ten steps'
        grace, so a mission finishing on its last step is not aborted)."""
        ex = self.executor
        if t1 > ex.mission_timeout_s + 10.0 * dt and not ex.finished:
            ex.abort(t1, "mission_timeout")
