"""The simulation loop: determinism, interruption, duration limit, CLI `run`."""

from __future__ import annotations

import dataclasses
import hashlib
import json

import pytest
from typer.testing import CliRunner

from auvcover.cli import app
from auvcover.errors import EXIT_ABORTED, EXIT_BAD_INPUT
from auvcover.mission.schema import load_mission
from auvcover.online import run
from auvcover.recording import Recorder, part_path, read_log


@pytest.fixture
def pier(repo):
    return load_mission(repo / "missions" / "pier.yaml")


def test_same_seed_same_bytes(pier, tmp_path):
    a = run(pier, Recorder(tmp_path / "a.mcap"), seed=4, duration_s=40.0)
    b = run(pier, Recorder(tmp_path / "b.mcap"), seed=4, duration_s=40.0)
    c = run(pier, Recorder(tmp_path / "c.mcap"), seed=5, duration_s=40.0)
    ha, hb, hc = (hashlib.sha256((tmp_path / f"{x}.mcap").read_bytes()).hexdigest() for x in "abc")
    assert ha == hb and ha != hc
    assert a.sim_time_s == pytest.approx(40.0) and a.aborted and a.reason == "duration_limit"
    assert b.completed_loops == 0 and c.planned_loops == 1
    log = read_log(tmp_path / "a.mcap")
    assert log.meta["seed"] == 4 and log.meta["name"] == "pier"
    assert len(log.t) == pytest.approx(40.0 * pier.executor.log_rate_hz, abs=1)
    assert log.state[0] == "dive" and log.plan is not None


def test_keyboard_interrupt_leaves_valid_log(pier, tmp_path):
    def progress(t, *_):
        if t > 25.0:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(pier, Recorder(tmp_path / "i.mcap"), progress=progress)
    assert not part_path(tmp_path / "i.mcap").exists()
    log = read_log(tmp_path / "i.mcap")
    kinds = [e.kind for e in log.events]
    assert kinds[-1] == "end" and log.events[-1].detail["reason"] == "interrupted"
    assert {"kind": "abort", "reason": "interrupted"} in [
        {"kind": e.kind, **e.detail} for e in log.events
    ]
    assert 25.0 <= log.t[-1] <= 31.0


def test_cli_run_json_and_exit_codes(pier, repo, tmp_path):
    runner = CliRunner()
    out = tmp_path / "log.mcap"
    res = runner.invoke(
        app,
        [
            "run",
            str(repo / "missions" / "pier.yaml"),
            "-o",
            str(out),
            "--json",
            "--duration-s",
            "30",
        ],
    )
    assert res.exit_code == EXIT_ABORTED, res.output
    doc = json.loads(res.stdout)
    for key in (
        "completed_loops",
        "planned_loops",
        "collisions",
        "sim_time_s",
        "wall_time_s",
        "real_time_factor",
        "log",
    ):
        assert key in doc
    assert doc["sim_time_s"] == pytest.approx(30.0) and doc["log"] == str(out)
    bad = runner.invoke(app, ["run", str(tmp_path / "missing.yaml"), "-o", str(out)])
    assert bad.exit_code == EXIT_BAD_INPUT
    bad = runner.invoke(
        app, ["run", str(repo / "missions" / "pier.yaml"), "-o", str(tmp_path / "no" / "x.mcap")]
    )
    assert bad.exit_code == EXIT_BAD_INPUT and "does not exist" in bad.output


def test_world_override_and_seed_streams(pier):
    short = dataclasses.replace(
        pier,
        executor=dataclasses.replace(pier.executor, mission_timeout_s=5.0, timeout_factor=1.0),
        plan=dataclasses.replace(pier.plan, estimated_duration_s=1.0),  # 5 s is the longer
    )
    res = run(short, None)
    assert res.aborted and res.reason == "mission_timeout" and res.log is None
    assert res.sim_time_s == pytest.approx(5.0, abs=0.2)


def test_cli_run_set_overrides_the_mission(repo, tmp_path):
    """`run --set KEY=VALUE` changes the flown mission (recorded in the log); a bad key or
    value exits 2 before anything is written."""
    runner = CliRunner()
    out = tmp_path / "log.mcap"
    pier_yaml = str(repo / "missions" / "pier.yaml")
    args = ["run", pier_yaml, "-o", str(out), "--quiet", "--duration-s", "10"]
    res = runner.invoke(app, [*args, "--set", "executor.log_rate_hz=2", "--set", "seed=7"])
    assert res.exit_code == EXIT_ABORTED, res.output
    log = read_log(out)
    assert log.meta["mission"]["executor"]["log_rate_hz"] == 2.0 and log.meta["seed"] == 7
    assert len(log.t) == pytest.approx(10 * 2, abs=1)  # telemetry at the overridden 2 Hz
    out.unlink()
    for bad, needle in (
        ("executor.log_rate_hz=0", "--set executor.log_rate_hz: expected a value > 0.0"),
        ("executor.lgo_rate_hz=2", "--set executor.lgo_rate_hz: unknown key"),
        ("transect.length_m=5", "--set transect.length_m: unknown key"),  # not a transect
    ):
        res = runner.invoke(app, [*args, "--set", bad])
        assert res.exit_code == EXIT_BAD_INPUT and needle in res.output, res.output
        assert "Traceback" not in res.output and not out.exists()
