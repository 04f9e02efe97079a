"""The simulation loop: determinism, interruption, duration limit, CLI `run`."""

from __future__ import annotations

import dataclasses
import hashlib
import json

import numpy as np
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


def test_the_prior_registration_is_logged_and_tracks_the_navigation_drift(repo, tmp_path):
    """``/safety/prior`` at the log rate: the shift of the prior the vehicle registered to
    its bottom-looking beams, which (the prior exact) is the navigation's drift est − true
    along the axes the beams observed. Measured on the seamount, seed 0, 150 s (over its
    flanks both horizontal axes are observed): drift (−0.138, 0.357) m, |drift| 0.383 m,
    shift (−0.115, 0.374) m with std (0.054, 0.045) m, final |shift − drift| 0.028 m
    horizontally (0.383 m without the registration: the shift would stay 0)."""
    from auvcover.report.metrics import prior_registration

    m = load_mission(repo / "missions" / "seamount.yaml")
    run(m, Recorder(tmp_path / "s.mcap"), seed=0, duration_s=150.0)
    log = read_log(tmp_path / "s.mcap")
    n = len(log.t)
    assert n == pytest.approx(150.0 * m.executor.log_rate_hz, abs=1)
    assert log.prior_shift.shape == log.prior_shift_std_m.shape == (n, 3)
    # every telemetry sample has its registration
    assert np.isfinite(log.prior_shift).all() and np.isfinite(log.prior_misfit_m).all()
    assert log.prior_trusted.all()  # measured: misfit median 0.018 m, max 0.029 m
    drift = (log.est_pose - log.true_pose)[-1, :2]
    assert np.linalg.norm(drift) > 0.3  # a drift worth tracking (0.383 m)
    assert (log.prior_shift_std_m[-1, :2] < 0.1).all()  # both horizontal axes observed
    err = float(np.linalg.norm(log.prior_shift[-1, :2] - drift))
    assert err < 0.15  # 0.028 m measured
    doc = prior_registration(log)
    assert doc["scoring"]["shift_error_h_m"] == pytest.approx(err)
    assert doc["final_shift_m"] == pytest.approx(log.prior_shift[-1].tolist())
    assert doc["untrusted_fraction"] == 0.0


def test_no_prior_on_board_no_prior_channel(pier, tmp_path):
    """Without the safety filter the vehicle has no prior: the log has no ``/safety/prior``
    and reads with NaN registration arrays."""
    from auvcover.recording import registry as reg
    from auvcover.recording.reader import iter_log_messages

    off = dataclasses.replace(pier, safety=dataclasses.replace(pier.safety, enabled=False))
    run(off, Recorder(tmp_path / "p.mcap"), duration_s=10.0)
    assert not list(iter_log_messages(tmp_path / "p.mcap", [reg.PRIOR]))
    log = read_log(tmp_path / "p.mcap")
    assert len(log.t) and np.isnan(log.prior_shift).all() and not log.prior_trusted.any()
