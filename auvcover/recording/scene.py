"""Meshes recorded in a log's scene channels (``/world/mesh``, ``/world/prior``) read back.

Shared by the report (the true world for coverage) and the replay (the prior the vehicle
had on board).
"""

from __future__ import annotations

import io
import os

import trimesh

from ..errors import RecordingError
from . import registry as reg
from .reader import iter_log_messages

__all__ = ["mesh_from_glb", "scene_mesh"]


def mesh_from_glb(data: bytes) -> trimesh.Trimesh:
    """One mesh (node transforms applied) from glTF binary bytes."""
    loaded = trimesh.load(io.BytesIO(bytes(data)), file_type="glb", force="mesh", process=False)
    if not isinstance(loaded, trimesh.Trimesh) or not len(loaded.faces):
        raise RecordingError("the log's world mesh is empty")
    return loaded


def scene_mesh(path: str | os.PathLike[str], topic: str = reg.WORLD_MESH) -> trimesh.Trimesh | None:
    """The mesh of the first model on ``topic`` in the log at ``path``, or None."""
    for _topic, _ns, msg in iter_log_messages(path, [topic]):
        for ent in getattr(msg, "entities", []):
            for model in getattr(ent, "models", []):
                if model.data:
                    return mesh_from_glb(model.data)
    return None
