"""Replay a log through the on-line stack, without the simulator: the seam a real vehicle
plugs into.

A log written with :class:`~auvcover.recording.inputs.InputRecorder` holds what the stack
was fed (the navigation estimate and DVL velocity after every step, every beam batch the map
got, every ping of the bottom-looking beams, at full precision) beside the setpoints it
commanded (``/control/setpoint``) and the prior it had on board (``/world/prior``, or
``/world/mesh`` when the prior is the truth itself). :func:`replay_log` builds a fresh
:class:`~auvcover.online.stack.OnlineStack` from the log's mission, feeds it those inputs on
the same schedule as the step loop (beams before each map read: the safety filter at every
step, a map reset, a profile estimate) and collects its setpoints at the recorded stamps.
Executor, map, estimator and safety filter are all replayed: nothing of the simulator is
needed, so the setpoints agree with the log everywhere.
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
from ..recording.scene import scene_mesh
from ..sensors import AltimeterReading, SonarBatch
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
    topics = (reg.META, reg.INPUT_NAV, reg.INPUT_BEAMS, reg.INPUT_ALTIMETER, reg.SETPOINT)
    meta: dict | None = None
    nav: list[tuple[int, list[float], list[float]]] = []
    beams: list[tuple[float, SonarBatch]] = []
    pings: list[tuple[float, AltimeterReading]] = []
    setpoints: dict[int, list[float]] = {}
    for topic, t_ns, doc in iter_log_messages(path, topics):
        if topic == reg.META:
            meta = doc
        elif topic == reg.INPUT_NAV:
            nav.append((t_ns, doc["eta"], doc.get("nu", [0.0] * 4)))
        elif topic == reg.INPUT_ALTIMETER:
            rng = [math.nan if r is None else r for r in doc["range_m"]]
            ping = AltimeterReading(
                t=float(doc["t"]),
                range_m=np.array(rng, dtype=float),
                dirs_body=np.array(doc["dirs_body"], dtype=float).reshape(-1, 3),
                mount_m=np.array(doc["mount_m"], dtype=float),
            )
            pings.append((ping.t, ping))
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
    pings.sort(key=lambda x: x[0])
    etas = [np.array(eta, dtype=float) for _, eta, _ in nav]
    nus = [np.array(nu, dtype=float) for _, _, nu in nav]
    prior = None
    if mission.safety.enabled:
        prior = scene_mesh(path, reg.WORLD_PRIOR) or scene_mesh(path, reg.WORLD_MESH)
    stack = OnlineStack(mission, prior_mesh=prior)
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
    pinged = 0
    for k in range(len(etas) - 1):
        t = k * dt
        if ex.finished:
            break
        if stack.reset_due:
            feed(t)
            stack.reset_map()
        nu = stack.command(t, dt, etas[k])
        feed(t)  # the safety filter reads the map as the loop left it
        nu = stack.guard(t, nu, etas[k], nus[k][:3])
        t1 = t + dt
        replayed[int(round(t1 * _NS))] = nu
        while pinged < len(pings) and pings[pinged][0] <= t1 + 1e-9:
            stack.sense_altimeter(pings[pinged][1], etas[k + 1])
            pinged += 1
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
