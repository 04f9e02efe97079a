"""Replay a log through the on-line stack, without the simulator: the seam a real vehicle
plugs into.

A log written with :class:`~auvcover.recording.inputs.InputRecorder` holds what the stack
was fed (the navigation estimate after every step, every beam batch the map got, at full
precision) beside the setpoints it commanded (``/control/setpoint``). :func:`replay_log`
builds a fresh :class:`~auvcover.online.stack.OnlineStack` from the log's mission, feeds it
those inputs on the same schedule as the step loop (beams before each map read: a map
reset, a profile estimate) and collects its setpoints at the recorded stamps.

The safety-filter stage is not replayed: today's legacy back-off reads the true world, so
the setpoints agree with the log outside back-offs (a log without ``near_miss`` events
agrees everywhere).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import RecordingError
from ..mission.schema import mission_from_mapping
from ..recording import registry as reg
from ..recording.reader import iter_log_messages
from ..sensors import SonarBatch
from .stack import OnlineStack

__all__ = ["Replay", "replay_log"]

_NS = 1_000_000_000


@dataclass(frozen=True, eq=False)
class Replay:
    """Recorded and replayed setpoints at the log's setpoint stamps.

    t_s : (n,) stamps [s] (the end of the step each setpoint was flown over).
    recorded : (n, 4) the log's ``/control/setpoint`` u, v, w [m/s], r [rad/s].
    replayed : (n, 4) the replayed stack's setpoints, rounded as the log rounds them.
    steps : steps replayed.
    """

    t_s: np.ndarray
    recorded: np.ndarray
    replayed: np.ndarray
    steps: int


def _batch(doc: dict) -> SonarBatch:
    t = np.array(doc["t"], dtype=float)
    est = np.array(doc["est_pose"], dtype=float).reshape(-1, 4)
    rng = np.array([math.nan if r is None else r for r in doc["range_m"]], dtype=float)
    return SonarBatch(
        t,
        np.array(doc["bearing_rad"], dtype=float),
        rng,
        np.full_like(est, math.nan),  # a real vehicle has no true pose
        est,
        doc["plane"],
        np.array(doc["mount_m"], dtype=float),
    )


def replay_log(path: str | os.PathLike[str]) -> Replay:
    """Feed the recorded inputs of the log at ``path`` through a fresh on-line stack.

    Raises :class:`~auvcover.errors.RecordingError` when the log has no recorded inputs.
    """
    topics = (reg.META, reg.INPUT_NAV, reg.INPUT_BEAMS, reg.SETPOINT)
    meta: dict | None = None
    nav: list[tuple[int, list[float]]] = []
    beams: list[tuple[float, SonarBatch]] = []
    setpoints: dict[int, list[float]] = {}
    for topic, t_ns, doc in iter_log_messages(path, topics):
        if topic == reg.META:
            meta = doc
        elif topic == reg.INPUT_NAV:
            nav.append((t_ns, doc["eta"]))
        elif topic == reg.INPUT_BEAMS:
            beams.append((float(doc["at"]), _batch(doc)))
        else:
            setpoints[t_ns] = [math.nan if doc[k] is None else doc[k] for k in _SETPOINT_KEYS]
    if meta is None or not nav:
        raise RecordingError(
            "the log has no recorded on-line inputs (/online/nav)",
            where=str(path),
            hint="record it with auvcover.recording.inputs.InputRecorder",
        )
    mission = mission_from_mapping(
        {**meta["mission"], "plan": meta["plan"]}, where=str(path), base_dir=Path(path).parent
    )
    nav.sort(key=lambda x: x[0])
    beams.sort(key=lambda x: x[0])
    etas = [np.array(eta, dtype=float) for _, eta in nav]
    stack = OnlineStack(mission)
    ex = stack.executor
    dt = float(meta["dt_s"])
    fed = 0

    def feed(upto: float) -> None:
        # the batches the loop had given the map by ``upto``, in their order
        nonlocal fed
        while fed < len(beams) and beams[fed][0] <= upto + 1e-6:
            stack.sense(beams[fed][1])
            fed += 1

    replayed: dict[int, np.ndarray] = {}
    k = 0
    for k in range(len(etas) - 1):
        t = k * dt
        if ex.finished:
            break
        if stack.reset_due:
            feed(t)
            stack.reset_map()
        nu = stack.command(t, dt, etas[k])
        t1 = t + dt
        replayed[int(round(t1 * _NS))] = nu
        if stack.estimation_due(t1):
            feed(t1)
            stack.estimate(t1, etas[k + 1])
        stack.end_step(t1, dt)
    stamps = sorted(s for s in setpoints if s in replayed)
    return Replay(
        t_s=np.array(stamps, dtype=float) / _NS,
        recorded=np.array([setpoints[s] for s in stamps], dtype=float).reshape(-1, 4),
        replayed=np.array([[round(float(x), 4) for x in replayed[s]] for s in stamps]).reshape(
            -1, 4
        ),
        steps=k + 1,
    )


_SETPOINT_KEYS = ("u_mps", "v_mps", "w_mps", "r_radps")
