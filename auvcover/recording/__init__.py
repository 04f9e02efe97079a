"""Mission logs: MCAP writer and reader (``log.mcap``), channel registry, :class:`MissionLog`."""

from .reader import (
    Recovery,
    iter_log_messages,
    read_log,
    read_log_recovered,
    recover_log,
    verify_log,
)
from .types import Event, MissionLog, RegionTrack
from .writer import Recorder, RecorderOptions, part_path

__all__ = [
    "Event",
    "MissionLog",
    "RegionTrack",
    "Recorder",
    "RecorderOptions",
    "part_path",
    "read_log",
    "iter_log_messages",
    "read_log_recovered",
    "recover_log",
    "verify_log",
    "Recovery",
]
