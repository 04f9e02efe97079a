"""Mission logs: MCAP writer and reader (``log.mcap``), channel registry, :class:`MissionLog`."""

from .reader import iter_log_messages, read_log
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
]
