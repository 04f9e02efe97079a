"""Meshes recorded in a log's scene channels (``/world/mesh``, ``/world/prior``) read back.

Shared by the report (the true world for coverage) and the replay (the prior the vehicle
had on board).
"""

from __future__ import annotations

import os

import trimesh

from ..errors import RecordingError
from . import registry as reg
from .gltf import mesh_from_world_glb
from .reader import iter_log_messages

__all__ = ["mesh_from_glb", "scene_mesh"]


def mesh_from_glb(data: bytes) -> trimesh.Trimesh:
    """The world mesh (NED, frame ``world``) of a logged glTF binary, placed as a viewer does
    (:func:`auvcover.recording.gltf.mesh_from_world_glb`)."""
    loaded = mesh_from_world_glb(data)
    if not isinstance(loaded, trimesh.Trimesh) or not len(loaded.faces):
        raise RecordingError("the log's world mesh is empty")
    return loaded


def scene_mesh(
    path: str | os.PathLike[str], topic: str = reg.WORLD_MESH, *, recover: bool = False
) -> trimesh.Trimesh | None:
    """The mesh of the first model on ``topic`` in the log at ``path``, or None
    (``recover``: read a damaged or truncated log's intact chunks)."""
    for _topic, _ns, msg in iter_log_messages(path, [topic], recover=recover):
        for ent in getattr(msg, "entities", []):
            for model in getattr(ent, "models", []):
                if model.data:
                    return mesh_from_glb(model.data)
    return None
