"""`auvcover sweep` on the command line: bad input is one line and exit 2 before any run,
gates, --json (issue 12)."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from auvcover.cli import app


def _invoke(args):
    return CliRunner().invoke(app, ["sweep", *args])


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--seeds", "5-2"], "--seeds: range '5-2' runs backwards"),
        (["--seeds", "a-b"], "--seeds: expected N or N-M"),
        (["--set", "current.gust_mps=0,-0.1"], "current.gust_mps"),
        (["--set", "sonar.nope=1,2"], "--set sonar.nope: unknown key"),
        (["--worlds", "volcano:x"], "unknown world kind 'volcano'"),
        (["--worlds", "builtin:pier", "--plan-set", "offset=3"], "unknown plan option"),
        (["--fail-if", "collision_runs>>0"], "--fail-if"),
        (["--duration-s", "-3"], "--duration-s"),
        (["--scheduler", "tcp://127.0.0.1:9"], "cannot reach the Dask scheduler"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(repo, tmp_path, extra, message):
    out = tmp_path / "camp"
    res = _invoke([str(repo / "missions/c_object.yaml"), "-o", str(out), "--quiet", *extra])
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("error: ") and message in lines[0], lines[0]
    assert not (out / "runs.parquet").exists()


def test_missing_output_parent_is_bad_input(repo, tmp_path):
    res = _invoke([str(repo / "missions/c_object.yaml"), "-o", str(tmp_path / "a/b"), "-q"])
    assert res.exit_code == 2
    assert "does not exist" in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_gates_json_and_existing_table(repo, tmp_path):
    out = tmp_path / "camp"
    base = [str(repo / "missions/c_object.yaml"), "--seeds", "0-1", "--duration-s", "5"]
    base += ["-o", str(out), "--workers", "1"]
    res = _invoke([*base, "--json", "--fail-if", "collision_runs>0", "--fail-if", "runs>1"])
    assert res.exit_code == 1, res.output  # runs>1 holds
    doc = json.loads(res.stdout)
    assert doc["runs"] == 2 and doc["error_runs"] == 0 and doc["collision_runs"] == 0
    assert doc["sim_time_h"] == pytest.approx(10.0 / 3600.0)
    assert "gate FAILED: runs>1 (value 2)" in res.stderr
    assert "gate passed: collision_runs>0 (value 0)" in res.stderr
    for name in ("runs.parquet", "runs.csv", "summary.json", "sweep.html"):
        assert (out / name).is_file()
    again = _invoke([*base, "-q"])
    assert again.exit_code == 2 and "--resume" in again.stderr
    resumed = _invoke([*base, "--resume", "--json", "--fail-if", "error_runs>0"])
    assert resumed.exit_code == 0, resumed.output
    assert json.loads(resumed.stdout)["runs"] == 2
    bad_key = _invoke([*base, "--resume", "-q", "--fail-if", "no_such_figure>0"])
    assert bad_key.exit_code == 2 and "unknown key 'no_such_figure'" in bad_key.stderr


def test_existing_cluster_by_address(repo, tmp_path, client):
    """--scheduler: the runs go to the cluster at that address (here an in-process one)."""
    out = tmp_path / "camp"
    res = _invoke(
        [
            str(repo / "missions/c_object.yaml"),
            "--seeds",
            "0-1",
            "--duration-s",
            "4",
            "-o",
            str(out),
            "--scheduler",
            client.scheduler.address,
            "--json",
        ]
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["runs"] == 2
    both = _invoke(
        [str(repo / "missions/c_object.yaml"), "-o", str(tmp_path / "x"), "-q"]
        + ["--scheduler", client.scheduler.address, "--workers", "2"]
    )
    assert both.exit_code == 2 and "--workers" in both.stderr
