"""`auvcover run --map-out`: the local OctoMap is exported as .bt (issue 3 §5, export)."""

from __future__ import annotations

import numpy as np
import octomap
import trimesh
import yaml
from typer.testing import CliRunner

from auvcover.bathymetry import builtin
from auvcover.cli import app


def test_map_out_writes_a_readable_octree(tmp_path, repo):
    # the map lives in the navigation frame: with exact GPS and no heading bias it overlays
    # the truth, so cells can be checked against the true surface
    data = yaml.safe_load((repo / "missions" / "pier.yaml").read_text())
    data["navigation"].update(gps_noise_m=0.0, heading_bias_deg=0.0)
    mission = tmp_path / "pier.yaml"
    mission.write_text(yaml.safe_dump(data, sort_keys=False))
    bt = tmp_path / "map.bt"
    res = CliRunner().invoke(
        app,
        [
            "run",
            str(mission),
            "-o",
            str(tmp_path / "log.mcap"),
            "--duration-s",
            "150",
            "--map-out",
            str(bt),
            "--quiet",
        ],
    )
    # stopped by --duration-s before the loop closed: aborted (3), but both files are written
    assert res.exit_code == 3, res.output
    assert (tmp_path / "log.mcap").is_file()
    tree = octomap.OcTree(0.1)
    assert tree.readBinary(str(bt).encode())
    assert tree.getResolution() == 0.2
    occupied = [it.getCoordinate() for it in tree.begin_leafs() if tree.isNodeOccupied(it)]
    assert len(occupied) > 50
    # occupied cells lie on the true surface (pier walls, seabed): within a cell or two
    pts = np.array(occupied)
    mesh = builtin("pier").mesh
    _, dist, _ = trimesh.proximity.closest_point(mesh, pts)
    assert np.median(dist) < 0.2
    assert np.mean(dist < 0.5) > 0.9


def test_map_out_in_missing_folder_fails_before_running(tmp_path, repo):
    res = CliRunner().invoke(
        app,
        [
            "run",
            str(repo / "missions" / "pier.yaml"),
            "-o",
            str(tmp_path / "log.mcap"),
            "--map-out",
            str(tmp_path / "nope" / "map.bt"),
        ],
    )
    assert res.exit_code == 2
    assert "--map-out" in res.output and "does not exist" in res.output
    assert not (tmp_path / "log.mcap").exists()
