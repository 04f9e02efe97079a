"""What Foxglove / Lichtblick show: the logged scene decoded as a viewer decodes it (issue 15).

Both viewers turn every glTF scene by R_x(+90°) (Y-up → Z-up, ``ModelCache.ts`` ``loadGltf``);
the world GLB's node transform must undo that so the mesh sits in ``world`` with the poses.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from auvcover.bathymetry import builtin
from auvcover.mission.schema import load_mission
from auvcover.online import run
from auvcover.recording import Recorder, iter_log_messages, read_log
from auvcover.recording import registry as reg
from auvcover.recording.gltf import decode_glb, mesh_from_world_glb
from auvcover.sim.world import world_mesh_of

REPO = Path(__file__).resolve().parents[2]

#: what three.js does to a glTF scene in both viewers: rotateX(Math.PI / 2)
_VIEWER = trimesh.transformations.rotation_matrix(math.pi / 2, [1.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def pier_log(tmp_path_factory):
    mission = load_mission(REPO / "missions" / "pier.yaml")
    path = tmp_path_factory.mktemp("scene") / "pier.mcap"
    run(mission, Recorder(path), seed=1, duration_s=120.0)
    return path


def _models(path, topic):
    out = []
    for _t, _ns, msg in iter_log_messages(path, [topic]):
        for ent in msg.entities:
            out.extend((ent.frame_id, m) for m in ent.models)
    return out


def _viewer_vertices_three_js(glb: bytes) -> np.ndarray:
    """Independent of auvcover's decoder: trimesh applies the node transforms (as
    GLTFLoader does), then the viewers' R_x(+90°)."""
    scene = trimesh.load(io.BytesIO(glb), file_type="glb", process=False)
    mesh = scene.to_geometry() if isinstance(scene, trimesh.Scene) else scene
    return trimesh.transform_points(mesh.vertices, _VIEWER)


def test_world_mesh_lands_on_the_bathymetry_in_the_pose_frame(pier_log):
    ((frame, model),) = _models(pier_log, reg.WORLD_MESH)
    assert frame == "world" and model.media_type == "model/gltf-binary"
    # the SceneEntity and the model add nothing of their own
    assert (model.pose.position.x, model.pose.position.y, model.pose.position.z) == (0, 0, 0)
    assert model.pose.orientation.w == 1.0
    truth = world_mesh_of(builtin("pier"))
    for verts in (
        _viewer_vertices_three_js(model.data),
        np.vstack([v for v, _f in decode_glb(model.data)]),
    ):
        assert verts.shape == truth.vertices.shape
        dist, _ = cKDTree(truth.vertices).query(verts)
        assert dist.max() < 0.01  # 1 cm
    # the poses are in the same frame: the true vehicle is in the water, and the nearest
    # surface is no farther than the true following distance the simulator measured
    log = read_log(pier_log)
    shown = trimesh.Trimesh(_viewer_vertices_three_js(model.data), truth.faces, process=False)
    follow = np.isfinite(log.true_distance_m)
    assert follow.sum() > 20
    _, near, _ = trimesh.proximity.closest_point(shown, log.true_pose[follow, :3])
    assert np.all(near <= log.true_distance_m[follow] + 0.01)
    assert np.median(near) > 0.5 * np.median(log.true_distance_m[follow])
    for _t, _ns, msg in iter_log_messages(pier_log, [reg.TRUTH_POSE, reg.NAV_POSE, reg.PLAN]):
        frames = {e.frame_id for e in msg.entities} if hasattr(msg, "entities") else {msg.frame_id}
        assert frames == {"world"}


def test_a_glb_without_the_node_transform_would_be_shown_rotated():
    # the layout written before issue 15: raw NED vertices, no node transform
    mesh = world_mesh_of(builtin("pier"))
    legacy = mesh.export(file_type="glb")
    dist, _ = cKDTree(mesh.vertices).query(_viewer_vertices_three_js(legacy))
    assert dist.max() > 5.0
    # ... and a report still reads such an old log's mesh as stored
    assert np.allclose(mesh_from_world_glb(legacy).vertices, mesh.vertices)


def test_prior_mesh_is_placed_like_the_world(tmp_path):
    mesh = world_mesh_of(builtin("pier"))
    prior = mesh.copy()
    prior.apply_translation([2.0, -3.0, 1.0])
    path = tmp_path / "p.mcap"
    with Recorder(path) as rec:
        rec.meta({"name": "t", "type": "coverage", "seed": 0, "dt_s": 0.1, "plan": None})
        rec.world_mesh(mesh)
        rec.prior_mesh(prior)
    ((frame, model),) = _models(path, reg.WORLD_PRIOR)
    assert frame == "world"
    shown = _viewer_vertices_three_js(model.data)
    assert np.abs(shown - prior.vertices).max() < 0.01
    assert np.abs(mesh_from_world_glb(model.data).vertices - prior.vertices).max() < 1e-4


def test_true_and_estimated_frames_and_the_map_on_the_true_mesh(pier_log):
    log = read_log(pier_log)
    tfs: dict[str, list[tuple[int, np.ndarray]]] = {}
    for _t, ns, msg in iter_log_messages(pier_log, [reg.TF]):
        p = msg.translation
        tfs.setdefault(f"{msg.parent_frame_id}>{msg.child_frame_id}", []).append(
            (ns, np.array([p.x, p.y, p.z]))
        )
    assert set(tfs) == {"map>world", "world>base_link", "world>base_link_nav"}
    true_tf = np.array([p for _ns, p in tfs["world>base_link"]])
    nav_tf = np.array([p for _ns, p in tfs["world>base_link_nav"]])
    assert len(true_tf) == len(nav_tf) == len(log.t)
    assert np.allclose(true_tf, log.true_pose[:, :3], atol=1e-9)
    assert np.allclose(nav_tf, log.est_pose[:, :3], atol=1e-9)
    gap = np.linalg.norm(nav_tf - true_tf, axis=1)
    assert gap.max() > 0.05  # the drift is visible between the two frames

    # the tracks: line strips in world, pieces joined end to start, every sample on them
    for topic, pose in ((reg.TRUTH_TRACK, log.true_pose), (reg.NAV_TRACK, log.est_pose)):
        pieces = []
        for _t, _ns, m in iter_log_messages(pier_log, [topic]):
            (ent,) = m.entities
            assert ent.frame_id == "world"
            pieces.append(np.array([[p.x, p.y, p.z] for p in ent.lines[0].points]))
        assert len(pieces) >= 100 and len({id(p) for p in pieces}) == len(pieces)
        for a, b in zip(pieces, pieces[1:], strict=False):
            assert np.array_equal(a[-1], b[0])
        track = np.vstack([pieces[0]] + [p[1:] for p in pieces[1:]])
        assert np.allclose(track, pose[:, :3], atol=1e-9)

    scans = [m for _t, _ns, m in iter_log_messages(pier_log, [reg.SONAR])]
    assert scans and {s.frame_id for s in scans} == {reg.FRAME_NAV}

    clouds = [m for _t, _ns, m in iter_log_messages(pier_log, [reg.MAP])]
    assert {c.frame_id for c in clouds} == {"world"}
    pts = np.frombuffer(clouds[-1].data, dtype=np.float32).reshape(-1, 3).astype(float)
    assert len(pts) > 100
    # the map is built from the navigation estimate: its cells are off the true mesh by at
    # most the drift (position, plus heading error times the sonar range) and a cell
    mission = log.meta["mission"]
    max_range = float(mission["sonar"]["max_range_m"])
    resolution = float(mission["mapping"]["resolution_m"])
    dpsi = np.abs(np.angle(np.exp(1j * (log.est_pose[:, 3] - log.true_pose[:, 3]))))
    drift = gap.max() + dpsi.max() * max_range + resolution
    _, dist, _ = trimesh.proximity.closest_point(world_mesh_of(builtin("pier")), pts)
    assert np.quantile(dist, 0.99) <= drift
    assert np.median(dist) <= gap.max() + resolution
