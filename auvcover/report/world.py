"""The true world a report measures coverage against.

In order: the ``--world`` override (a file or ``builtin:NAME``, loaded like a mission's
``world.source``); the mesh embedded in the log (``/world/mesh``, glTF binary in a Foxglove
SceneUpdate, written once by ``auvcover run``); the world named in the log's ``/meta``
(``world`` section, resolved against ``base_dir`` when recorded). None when none is usable:
the report then has no coverage section, and says why.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from ..config import from_mapping
from ..errors import AuvcoverError, RecordingError, ReportError
from ..recording.scene import mesh_from_glb, scene_mesh
from ..recording.types import MissionLog

__all__ = ["mesh_from_glb", "embedded_world_mesh", "load_world_mesh", "world_mesh_for_log"]

log = logging.getLogger(__name__)


def embedded_world_mesh(
    path: str | os.PathLike[str], topic: str | None = None, *, recover: bool = False
) -> trimesh.Trimesh | None:
    """The world mesh recorded in the log (``topic``: ``/world/prior`` for the degraded prior
    the plan was made on), or None if the log has none (``recover``: read a damaged or
    truncated log's intact chunks)."""
    from ..recording import registry as reg

    try:
        return scene_mesh(path, topic or reg.WORLD_MESH, recover=recover)
    except RecordingError as exc:
        raise ReportError(exc.message, where=exc.where, hint=exc.hint) from None


def load_world_mesh(
    source: str, base_dir: Path, world: dict[str, Any] | None = None
) -> trimesh.Trimesh:
    """Load a true world like a mission does (``source`` a path or ``builtin:NAME``)."""
    from ..environment import WorldConfig
    from ..sim.world import load_world

    data = dict(world or {})
    data["source"] = source
    cfg = from_mapping(WorldConfig, data, "world")
    return load_world(cfg, base_dir, np.random.default_rng(0)).mesh


def world_mesh_for_log(
    log_data: MissionLog,
    path: str | os.PathLike[str],
    override: str | None = None,
    *,
    recover: bool = False,
) -> tuple[trimesh.Trimesh | None, str]:
    """The true world mesh for ``log_data`` read from ``path``, and where it came from.

    Returns ``(mesh or None, description)``; a failing ``override`` raises (the user named it).
    """
    if override is not None:
        return load_world_mesh(override, Path.cwd()), override
    mesh = embedded_world_mesh(path, recover=recover)
    if mesh is not None:
        return mesh, "embedded in the log"
    world = log_data.meta.get("world")
    source = world.get("source") if isinstance(world, dict) else log_data.meta.get("world_source")
    if not source:
        return None, "the log names no world (use --world)"
    base = Path(log_data.meta.get("base_dir") or Path(path).resolve().parent)
    try:
        return load_world_mesh(str(source), base, world if isinstance(world, dict) else None), str(
            source
        )
    except AuvcoverError as exc:
        log.warning("cannot load the world %s named in the log: %s", source, exc)
        return None, f"cannot load {source} ({exc}); use --world"
