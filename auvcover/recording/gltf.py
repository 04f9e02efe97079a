"""glTF binary (GLB) of a world mesh, laid out so that Foxglove and Lichtblick show it in place.

glTF is Y-up, and both viewers turn every glTF scene from Y-up to their Z-up convention:
``gltf.scene.rotateX(Math.PI / 2)`` in Lichtblick's and Foxglove Studio's ``ModelCache.ts``
(``packages/suite-base/src/panels/ThreeDeeRender/ModelCache.ts``, ``loadGltf``). A mesh
whose vertices are NED coordinates of the ``world`` frame therefore carries one node
transform, :data:`NED_TO_GLTF` = R_x(−90°), which undoes that rotation: the viewer's
R_x(+90°) · R_x(−90°) = I, and the vertices land where the poses, the plan and the map are
(all in ``world``). The vertex data stays raw NED (z = depth, metres).

:func:`decode_glb` reads a GLB the way a viewer does (node transforms composed from the
scene's roots, then :data:`VIEWER_Y_UP_TO_Z_UP`); :func:`mesh_from_world_glb` gives the
world mesh back, also from logs written before the node transform existed.
"""

from __future__ import annotations

import json
import struct
from typing import Any

import numpy as np
import trimesh

__all__ = [
    "NED_TO_GLTF",
    "VIEWER_Y_UP_TO_Z_UP",
    "world_glb",
    "decode_glb",
    "mesh_from_world_glb",
]

#: R_x(−90°) as a 4×4 matrix (y' = z, z' = −y), exact: the node transform of a world GLB
NED_TO_GLTF = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)
#: R_x(+90°): what Foxglove and Lichtblick apply to every glTF scene (Y-up → Z-up)
VIEWER_Y_UP_TO_Z_UP = NED_TO_GLTF.T.copy()
#: name of the node that carries :data:`NED_TO_GLTF` (marks a log written with it)
NODE_NAME = "world_ned"

_GLB_MAGIC = 0x46546C67  # "glTF" little-endian
_CHUNK_JSON = 0x4E4F534A
_CHUNK_BIN = 0x004E4942
_COMPONENTS = {5121: np.uint8, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def world_glb(mesh: trimesh.Trimesh) -> bytes:
    """GLB of ``mesh`` (vertices NED [m] in ``world``) with the :data:`NED_TO_GLTF` node."""
    scene = trimesh.Scene()
    scene.add_geometry(mesh, node_name=NODE_NAME, geom_name="world", transform=NED_TO_GLTF)
    return bytes(scene.export(file_type="glb"))


def _chunks(data: bytes) -> tuple[dict[str, Any], bytes]:
    magic, _version, length = struct.unpack_from("<III", data, 0)
    if magic != _GLB_MAGIC or length > len(data):
        raise ValueError("not a glTF binary")
    doc: dict[str, Any] | None = None
    binary = b""
    off = 12
    while off + 8 <= length:
        n, kind = struct.unpack_from("<II", data, off)
        body = data[off + 8 : off + 8 + n]
        if kind == _CHUNK_JSON:
            doc = json.loads(body)
        elif kind == _CHUNK_BIN:
            binary = body
        off += 8 + n
    if doc is None:
        raise ValueError("glTF binary without a JSON chunk")
    return doc, binary


def _accessor(doc: dict[str, Any], binary: bytes, index: int) -> np.ndarray:
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    dtype = np.dtype(_COMPONENTS[acc["componentType"]])
    width = _WIDTH[acc["type"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    stride = view.get("byteStride", dtype.itemsize * width)
    count = acc["count"]
    size = dtype.itemsize * width
    raw = np.frombuffer(binary, dtype=np.uint8, count=stride * (count - 1) + size, offset=start)
    rows = np.lib.stride_tricks.as_strided(raw, shape=(count, size), strides=(stride, 1))
    return np.ascontiguousarray(rows).view(dtype).reshape(count, width)


def _local(node: dict[str, Any]) -> np.ndarray:
    if "matrix" in node:
        return np.asarray(node["matrix"], dtype=float).reshape(4, 4).T  # column-major
    t = np.eye(4)
    if "scale" in node:
        t = np.diag([*node["scale"], 1.0]) @ t
    if "rotation" in node:
        x, y, z, w = node["rotation"]
        t = trimesh.transformations.quaternion_matrix([w, x, y, z]) @ t
    if "translation" in node:
        t[:3, 3] += node["translation"]
    return t


def decode_glb(data: bytes, *, viewer: bool = True) -> list[tuple[np.ndarray, np.ndarray]]:
    """The triangle meshes of a GLB as a Z-up viewer places them.

    Node transforms are composed from the default scene's roots; with ``viewer`` the
    Foxglove/Lichtblick rotation :data:`VIEWER_Y_UP_TO_Z_UP` is applied last.

    Returns
    -------
    list of (vertices (n, 3) float [m] in the frame of the SceneEntity, faces (m, 3) int).
    """
    doc, binary = _chunks(bytes(data))
    scene = doc["scenes"][doc.get("scene", 0)]
    out: list[tuple[np.ndarray, np.ndarray]] = []
    top = VIEWER_Y_UP_TO_Z_UP if viewer else np.eye(4)

    def visit(index: int, parent: np.ndarray) -> None:
        node = doc["nodes"][index]
        tf = parent @ _local(node)
        if "mesh" in node:
            for prim in doc["meshes"][node["mesh"]]["primitives"]:
                if prim.get("mode", 4) != 4:
                    continue
                v = _accessor(doc, binary, prim["attributes"]["POSITION"]).astype(float)
                v = v @ tf[:3, :3].T + tf[:3, 3]
                if "indices" in prim:
                    f = _accessor(doc, binary, prim["indices"]).reshape(-1, 3).astype(np.int64)
                else:
                    f = np.arange(len(v), dtype=np.int64).reshape(-1, 3)
                out.append((v, f))
        for child in node.get("children", []):
            visit(child, tf)

    for root in scene.get("nodes", []):
        visit(root, top)
    return out


def mesh_from_world_glb(data: bytes) -> trimesh.Trimesh:
    """The world mesh (NED [m], frame ``world``) of a logged GLB, as a viewer places it.

    Logs written before the :data:`NED_TO_GLTF` node (no node named :data:`NODE_NAME`)
    stored raw NED vertices without a transform: those are returned as stored.
    """
    doc, _ = _chunks(bytes(data))
    marked = any(n.get("name") == NODE_NAME for n in doc.get("nodes", []))
    parts = decode_glb(data, viewer=marked)
    if not parts:
        return trimesh.Trimesh()
    verts, faces, base = [], [], 0
    for v, f in parts:
        verts.append(v)
        faces.append(f + base)
        base += len(v)
    return trimesh.Trimesh(np.vstack(verts), np.vstack(faces), process=False)
