"""Mission logs: MCAP writer and reader (``log.mcap``), channel registry, :class:`MissionLog`."""

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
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

#: name → submodule; imported on first use (the writer brings the Foxglove SDK and
#: trimesh, ~0.5 s, which ``auvcover plan`` never needs)
_WHERE = {
    "Recovery": "reader",
    "iter_log_messages": "reader",
    "read_log": "reader",
    "read_log_recovered": "reader",
    "recover_log": "reader",
    "verify_log": "reader",
    "Event": "types",
    "MissionLog": "types",
    "RegionTrack": "types",
    "Recorder": "writer",
    "RecorderOptions": "writer",
    "part_path": "writer",
}


def __getattr__(name: str) -> Any:
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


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
