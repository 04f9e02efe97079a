"""What a run returns: :class:`MissionResult` (also ``auvcover run --json``), and the
progress callback's type."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

__all__ = ["MissionResult", "Progress"]

#: progress callback: (sim time [s], expected duration [s], completed loops, planned loops, state)
Progress = Callable[[float, float, int, int, str], None]


@dataclass(frozen=True)
class MissionResult:
    """What a run achieved (also the ``--json`` output of ``auvcover run``).

    Errors are over the telemetry samples taken while following (executor state ``follow``):
    ``true`` = δ − true distance in the following plane, ``est`` = δ − d̂.
    """

    name: str
    type: str
    seed: int
    completed_loops: int
    planned_loops: int
    collisions: int
    near_misses: int
    sim_time_s: float
    wall_time_s: float
    real_time_factor: float
    aborted: bool
    reason: str
    rms_true_error_m: float
    max_true_error_m: float
    rms_est_error_m: float
    max_est_error_m: float
    follow_samples: int
    turn90: int
    recoveries: int
    ceiling_turns: int
    min_clearance_m: float
    log: str | None = None
    log_bytes: int = 0
    log_messages: int = 0
    event_counts: dict[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (NaN → None)."""
        out = asdict(self)
        for k, v in out.items():
            if isinstance(v, float) and not math.isfinite(v):
                out[k] = None
            elif isinstance(v, float):
                out[k] = round(v, 4)
        return out
