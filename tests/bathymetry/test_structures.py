"""Random structure worlds (issue 12 item 1): each kind has the features of a real site, the
same seed gives the same bytes, and `plan` and `run` read the files like any mesh."""

from __future__ import annotations

import io
import json
import subprocess
import sys

import numpy as np
import pytest
import shapely
import trimesh

from auvcover.bathymetry import Bathymetry, load, structures
from auvcover.errors import BathymetryError, OutputError
from auvcover.planning import plan
from auvcover.planning.slicing import MeshSlicer
from auvcover.planning.types import PlanParams

#: one world per kind, default options (planned with >= 1 loop at Ω 5 and 3 m, see below)
SEEDS = {"wreck": 0, "reef": 0, "breakwater": 1, "pilings": 0}
DEPTH_M = 20.0


@pytest.fixture(scope="module")
def worlds(tmp_path_factory):
    out = tmp_path_factory.mktemp("worlds")
    res = {}
    for kind, seed in SEEDS.items():
        st = structures.build(kind, seed)
        path = out / f"{kind}.ply"
        path.write_bytes(structures.export_bytes(st.mesh, ".ply"))
        res[kind] = (st, path)
    return res


def _ned(mesh: trimesh.Trimesh) -> Bathymetry:
    """A FILE-frame (enu, z elevation) mesh as the readers make it: north, east, depth."""
    v = mesh.vertices
    m = trimesh.Trimesh(np.column_stack([v[:, 1], v[:, 0], -v[:, 2]]), mesh.faces[:, ::-1])
    return Bathymetry(source="test", origin=np.zeros(3), mesh=m)


def test_kinds():
    assert structures.KINDS == ("wreck", "reef", "breakwater", "pilings")


@pytest.mark.parametrize(
    ("args", "where", "valid"),
    [
        (("ship", 0), "KIND", "wreck, reef, breakwater, pilings"),
        (("reef", -1), "--seed", "[0, 2^32)"),
        (("reef", 2**32), "--seed", "[0, 2^32)"),
        (("reef", 1.5), "--seed", "[0, 2^32)"),
        (("reef", 0, {"seabed_depth_m": 5.0}), "--seabed-depth-m", "[8, 500]"),
        (("reef", 0, {"seabed_depth_m": float("nan")}), "--seabed-depth-m", "[8, 500]"),
        (("reef", 0, {"roughness_m": -0.1}), "--roughness-m", "[0, 1]"),
        (("reef", 0, {"roughness_m": 2.0}), "--roughness-m", "[0, 1]"),
    ],
)
def test_bad_arguments_one_line(args, where, valid):
    kw = args[2] if len(args) > 2 else {}
    with pytest.raises(BathymetryError) as e:
        structures.generate(args[0], args[1], **kw)
    msg = str(e.value)
    assert e.value.where == where and valid in msg and "\n" not in msg


@pytest.mark.parametrize("kind", structures.KINDS)
def test_open_mesh_with_holes_and_seabed(worlds, kind):
    st, _ = worlds[kind]
    s = structures.summarize(st.mesh)
    assert not s.watertight
    assert s.boundary_edges > 500 and s.holes >= 10
    assert 20_000 < s.triangles <= 200_000
    # the structure's own skin is holed too, not only the seabed's rim
    skin = trimesh.Trimesh(st.mesh.vertices, st.mesh.faces[: st.n_structure_faces])
    assert structures.summarize(skin).holes >= 5
    # its own seabed patch: the deepest vertices lie at the seabed depth ±0.6 m, reaching
    # 15 m and more beyond the structure
    sea = np.unique(st.mesh.faces[st.n_structure_faces :])
    z = st.mesh.vertices[sea, 2]
    assert abs(np.median(z) + DEPTH_M) < 0.6
    extent = np.ptp(st.mesh.vertices[sea, :2], axis=0)
    assert np.all(extent > np.ptp(st.smooth.vertices[:, :2], axis=0) + 25.0)


@pytest.mark.parametrize("kind", structures.KINDS)
def test_overhangs_and_flanks_widening_downwards(worlds, kind):
    st, _ = worlds[kind]
    skin = st.mesh.faces[: st.n_structure_faces]
    tri = trimesh.Trimesh(st.mesh.vertices, skin)
    above = tri.triangles_center[:, 2] > -DEPTH_M + 1.0
    down = (tri.face_normals[:, 2] < -0.5) & above
    assert tri.area_faces[down].sum() > 1.0  # [m²] looking down, over 1 m above the seabed
    # a horizontal section 0.5 m deeper reaches >= 0.3 m further out from the same body
    slicer = MeshSlicer(_ned(st.smooth).mesh, 0.05)
    grown = []
    for d in np.arange(DEPTH_M - 1.0, DEPTH_M - 9.0, -0.25):
        upper, lower = slicer.solid(d - 0.5), slicer.solid(d)
        if upper.is_empty:
            continue
        attached = [g for g in getattr(lower, "geoms", [lower]) if g.intersects(upper)]
        grown.append(shapely.union_all(attached).difference(upper.buffer(0.3)).area)
    assert max(grown) > 0.5  # [m²]


@pytest.mark.parametrize("kind", structures.KINDS)
def test_roughness_within_setting(worlds, kind):
    st, _ = worlds[kind]
    v = st.mesh.vertices[np.unique(st.mesh.faces[: st.n_structure_faces])]
    pick = np.random.default_rng(0).choice(len(v), 3000, replace=False)
    _, dist, _ = trimesh.proximity.closest_point(st.smooth, v[pick])
    rms = float(np.sqrt(np.mean(dist**2)))
    assert 0.5 * st.roughness_m <= rms <= 1.5 * st.roughness_m, rms


@pytest.mark.parametrize("rough", [0.0, 0.5])
def test_roughness_follows_the_setting(rough):
    st = structures.build("reef", 4, roughness_m=rough)
    v = st.mesh.vertices[np.unique(st.mesh.faces[: st.n_structure_faces])]
    pick = np.random.default_rng(0).choice(len(v), 3000, replace=False)
    _, dist, _ = trimesh.proximity.closest_point(st.smooth, v[pick])
    rms = float(np.sqrt(np.mean(dist**2)))
    if rough == 0.0:
        assert rms < 0.01
    else:
        assert 0.5 * rough <= rms <= 1.5 * rough


@pytest.mark.parametrize("kind", structures.KINDS)
def test_debris_around_the_base(worlds, kind):
    st, _ = worlds[kind]
    bodies = st.smooth.split(only_watertight=False)
    top = np.array([b.bounds[1, 2] + DEPTH_M for b in bodies])  # [m] above the seabed
    debris = (top >= 0.4) & (top <= 3.2)
    assert debris.sum() >= 4
    # and there is a main body rising several metres
    assert top.max() > 5.0


def test_same_seed_same_bytes_other_seed_other_mesh(worlds):
    st, path = worlds["reef"]
    again = structures.export_bytes(structures.generate("reef", SEEDS["reef"]), ".ply")
    assert again == path.read_bytes()
    other = structures.generate("reef", SEEDS["reef"] + 1)
    assert other.vertices.shape != st.mesh.vertices.shape or not np.allclose(
        other.vertices, st.mesh.vertices
    )
    deeper = structures.generate("reef", SEEDS["reef"], seabed_depth_m=30.0)
    assert deeper.bounds[0, 2] < -29.0


@pytest.mark.parametrize("kind", structures.KINDS)
@pytest.mark.parametrize("omega", [5.0, 3.0])
def test_plan_reads_the_file_and_finds_loops(worlds, kind, omega):
    _, path = worlds[kind]
    b = load(path)
    assert b.mesh is not None and not b.mesh.is_watertight
    cp = plan(b, PlanParams(offset_m=omega))
    assert len(cp.loops) >= 1
    for lp in cp.loops:
        assert DEPTH_M - 19.0 < lp.depth_m < DEPTH_M


def test_cli_generate_writes_the_same_bytes_and_a_summary(worlds, tmp_path):
    st, path = worlds["wreck"]
    out = tmp_path / "w.ply"
    cmd = [sys.executable, "-m", "auvcover", "world", "generate", "wreck"]
    r = subprocess.run(
        [*cmd, "--seed", str(SEEDS["wreck"]), "-o", str(out), "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    assert out.read_bytes() == path.read_bytes()  # another process, the same bytes
    doc = json.loads(r.stdout)
    assert doc["kind"] == "wreck" and doc["seed"] == SEEDS["wreck"]
    assert doc["watertight"] is False and doc["holes"] >= 10
    assert doc["triangles"] == structures.summarize(st.mesh).triangles


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["ship"], "KIND: unknown structure kind 'ship' (choose one of wreck, reef, breakwater"),
        (["reef", "--seed", "-3"], "--seed: expected an integer seed in [0, 2^32), got -3"),
        (["reef", "--roughness-m", "3"], "--roughness-m: expected a roughness RMS in [0, 1] m"),
        (["reef", "-o", "w.xyz"], "-o: cannot write a mesh as '.xyz'"),
        (["reef", "-o", "nowhere/w.ply"], "folder nowhere does not exist"),
    ],
)
def test_cli_bad_input_one_line_exit_2(tmp_path, args, text):
    r = subprocess.run(
        [sys.executable, "-m", "auvcover", "world", "generate", *args],
        capture_output=True,
        text=True,
        check=False,
        cwd=tmp_path,
    )
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and text in lines[0], r.stderr
    assert list(tmp_path.iterdir()) == []


def test_run_a_short_mission_on_a_generated_world(worlds, tmp_path):
    from auvcover.mission.schema import load_mission
    from auvcover.online import run
    from auvcover.planfile import plan_file
    from auvcover.recording import Recorder

    _, path = worlds["reef"]
    res = plan_file(str(path), PlanParams(offset_m=5.0), tmp_path / "mission.yaml")
    assert len(res.plan.loops) >= 1
    m = load_mission(res.mission_path)
    out = run(m, Recorder(tmp_path / "log.mcap"), seed=0, duration_s=120.0)
    assert out.sim_time_s == pytest.approx(120.0, abs=1.0)
    assert (tmp_path / "log.mcap").stat().st_size > 10_000
    assert out.collisions == 0


def test_export_refuses_a_non_mesh_suffix(worlds):
    st, _ = worlds["reef"]
    with pytest.raises(OutputError, match=r"-o: cannot write a mesh as '\.xyz'"):
        structures.export_bytes(st.mesh, ".xyz")
    stl = trimesh.load(io.BytesIO(structures.export_bytes(st.mesh, ".STL")), file_type="stl")
    assert len(stl.faces) == len(st.mesh.faces)
