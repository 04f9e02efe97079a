"""A recorder that also logs what the on-line stack was fed, at full precision: the
navigation estimate and the DVL's ground velocity after every step (``/online/nav``), every
beam batch the map got (``/online/beams``) and every ping of the bottom-looking beams
(``/online/altimeter``). With these a log can be replayed through the on-line stack without the
simulator (:func:`auvcover.online.replay.replay_log`), the seam a real vehicle plugs into.

Off by default (the plain :class:`~auvcover.recording.writer.Recorder`): the inputs are as
large as the rest of the log.
"""

from __future__ import annotations

import math

import numpy as np

from ..sensors import AltimeterReading, SonarBatch
from . import registry as reg
from .writer import Recorder, _dumps

__all__ = ["InputRecorder"]

_NAV_SPEC = reg.CHANNELS[reg.INPUT_NAV]
_BEAMS_SPEC = reg.CHANNELS[reg.INPUT_BEAMS]
_ALT_SPEC = reg.CHANNELS[reg.INPUT_ALTIMETER]


class InputRecorder(Recorder):
    """:class:`Recorder` plus the on-line stack's inputs (same parameters)."""

    def nav_input(self, t: float, eta: np.ndarray, nu: np.ndarray) -> None:
        """The navigation estimate (4,) and the body velocity ``nu`` (u, v, w from the DVL
        over ground [m/s], r [rad/s]) the stack gets at ``t``."""
        doc = {"eta": [float(x) for x in eta[:4]], "nu": [float(x) for x in nu[:4]]}
        self._write(_NAV_SPEC, t, _dumps(doc))

    def altimeter_input(self, ping: AltimeterReading) -> None:
        """A ping of the bottom-looking beams."""
        doc = {
            "t": ping.t,
            "range_m": [None if math.isnan(r) else r for r in ping.range_m.tolist()],
            "dirs_body": ping.dirs_body.tolist(),
            "mount_m": [float(x) for x in ping.mount_m],
        }
        self._write(_ALT_SPEC, ping.t, _dumps(doc))

    def beams_input(self, at: float, batch: SonarBatch) -> None:
        """A beam batch given to the map; ``at`` [s]: the end of its last step."""
        doc = {
            "at": at,
            "t": batch.t.tolist(),
            "bearing_rad": batch.bearing_rad.tolist(),
            "range_m": [None if math.isnan(r) else r for r in batch.range_m.tolist()],
            "est_pose": batch.est_pose.tolist(),
            "plane": batch.plane,
            "mount_m": [float(x) for x in batch.mount_m],
        }
        t0 = float(batch.t[0]) if len(batch) else at
        self._write(_BEAMS_SPEC, t0, _dumps(doc))
