"""`auvcover report` through the CLI: outputs, --json, gates, formats and every bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from mcap.writer import Writer
from typer.testing import CliRunner

from auvcover.cli import app
from auvcover.report.config import FigureConfig

runner = CliRunner()


def _run(*args):
    return runner.invoke(app, ["report", *map(str, args)])


def test_report_json_and_passing_gate(circle_mcap, tmp_path):
    out = tmp_path / "rep"
    res = _run(circle_mcap, "-o", out, "--json", "--fail-if", "true_distance_error_m.max>1.5")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    for key in (
        "true_distance_error_m",
        "distance_error_m",
        "slope_deg",
        "coverage_fraction",
        "per_loop",
        "overhead_survey",
    ):
        assert key in doc
    for stat in ("mean", "rms", "std", "p95", "max"):
        assert isinstance(doc["true_distance_error_m"][stat], float)
    # synthetic noise N(0, 0.2²): RMS close to 0.2
    assert doc["true_distance_error_m"]["rms"] == pytest.approx(0.2, abs=0.03)
    assert doc["coverage_fraction"] == pytest.approx(1.0, abs=0.02)
    assert doc["mission"]["world_mesh"] == "embedded in the log"
    assert doc["prior_registration"] is None  # the log has no /safety/prior
    assert json.loads((out / "report.json").read_text()) == doc
    for name in ("distance_slope", "top_view", "view_3d", "error_histograms", "coverage_map"):
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "report.html").stat().st_size > 10_000


def test_failing_gate_exits_1_naming_it(circle_mcap, tmp_path):
    res = _run(
        circle_mcap,
        "-o",
        tmp_path / "rep",
        "--format",
        "svg",
        "--fail-if",
        "true_distance_error_m.max>0.1",
        "--fail-if",
        "coverage_fraction<0.5",
    )
    assert res.exit_code == 1
    assert "FAILED: true_distance_error_m.max>0.1" in res.stderr
    assert "passed: coverage_fraction<0.5" in res.stderr
    assert (tmp_path / "rep" / "top_view.svg").read_text().lstrip().startswith("<?xml")


def test_pdf_figures(circle_mcap, tmp_path):
    res = _run(circle_mcap, "-o", tmp_path / "rep", "--format", "pdf", "--quiet")
    assert res.exit_code == 0, res.output
    assert (tmp_path / "rep" / "distance_slope.pdf").read_bytes()[:5] == b"%PDF-"
    assert "data:image/png;base64," in (tmp_path / "rep" / "report.html").read_text()


def _assert_bad_input(res, fragment):
    assert res.exit_code == 2, res.output
    assert fragment in res.stderr
    assert "Traceback" not in res.output
    assert len(res.stderr.strip().splitlines()) == 1


def test_unknown_gate_key_exit_2(circle_mcap, tmp_path):
    res = _run(
        circle_mcap, "-o", tmp_path / "rep", "--quiet", "--fail-if", "true_distance_error.max>1"
    )
    _assert_bad_input(res, "unknown key 'true_distance_error.max'")


def test_malformed_gate_exit_2_before_reading(tmp_path):
    res = _run(tmp_path / "missing.mcap", "-o", tmp_path / "rep", "--fail-if", "rms")
    _assert_bad_input(res, "expected KEY OP VALUE")


def test_missing_log(tmp_path):
    _assert_bad_input(_run(tmp_path / "missing.mcap", "-o", tmp_path / "rep"), "not found")


def test_not_an_mcap(tmp_path):
    p = tmp_path / "log.mcap"
    p.write_text("hello\n")
    _assert_bad_input(_run(p, "-o", tmp_path / "rep"), "not an MCAP")


def test_truncated_log(circle_mcap, tmp_path):
    p = tmp_path / "cut.mcap"
    data = circle_mcap.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    _assert_bad_input(_run(p, "-o", tmp_path / "rep"), "truncated")


def test_foreign_mcap(tmp_path):
    p = tmp_path / "other.mcap"
    with open(p, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="someone else")
        sid = w.register_schema("x", "jsonschema", b"{}")
        cid = w.register_channel("/chatter", "json", sid)
        w.add_message(cid, log_time=0, data=b"{}", publish_time=0)
        w.finish()
    _assert_bad_input(_run(p, "-o", tmp_path / "rep"), "not an auvcover log")


def test_bad_format_and_output(circle_mcap, tmp_path):
    _assert_bad_input(
        _run(circle_mcap, "-o", tmp_path / "rep", "--format", "gif"), "unknown figure format"
    )
    _assert_bad_input(_run(circle_mcap, "-o", tmp_path / "no" / "such" / "dir"), "does not exist")


def test_transect_report_has_the_side_view(repo, tmp_path, circle_mcap):
    """A transect's report adds the side view: the C object cut by the transect's plane
    (along-track −24…56 m: the 80 m seabed slab, start at north −16 m) and the track on it."""
    from auvcover.mission.schema import load_mission
    from auvcover.online import run
    from auvcover.recording import Recorder, read_log
    from auvcover.report.plots import plot_side_view
    from auvcover.sim.world import load_world

    m = load_mission(repo / "missions" / "c_object.yaml")
    log_path = tmp_path / "c.mcap"
    run(m, Recorder(log_path), duration_s=60.0)
    res = CliRunner().invoke(app, ["report", str(log_path), "-o", str(tmp_path / "r"), "-q"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "r" / "side_view.png").is_file()
    world = load_world(m.world, m.base_dir, np.random.default_rng(0))
    fig = plot_side_view(read_log(log_path), world.mesh, FigureConfig())
    lines = fig.axes[0].get_lines()
    (cut,) = [c for c in fig.axes[0].collections if c.get_label() == "structure"]
    structure = np.concatenate(cut.get_segments())
    assert structure[:, 0].min() == pytest.approx(-24.0, abs=0.01)
    assert structure[:, 0].max() == pytest.approx(56.0, abs=0.01)
    # the arms' front faces (north −4 m: 12 m along): the lower from the seabed (20 m) to
    # 18 m, the upper from 12 m to its top (10 m)
    face = structure[np.abs(structure[:, 0] - 12.0) < 1e-6, 1]
    assert {10.0, 12.0, 18.0, 20.0} <= set(np.round(face, 6))
    assert np.all(((face >= 10.0) & (face <= 12.0)) | ((face >= 18.0) & (face <= 20.0)))
    track = np.concatenate([ln.get_xdata() for ln in lines if ln.get_label().startswith("true")])
    assert -0.5 < track.min() and track.max() < 12.0  # 60 s: the seabed up to the lower arm
    # a coverage mission has no side view
    res = CliRunner().invoke(app, ["report", str(circle_mcap), "-o", str(tmp_path / "c"), "-q"])
    assert res.exit_code == 0 and not (tmp_path / "c" / "side_view.png").exists()
    assert (tmp_path / "c" / "top_view.png").is_file()


def test_distance_plot_leaves_out_a_long_dive():
    """A launch far from the structure (Medes: 2571 s of dive before the first profile) would
    squeeze the following into a corner: the time axis starts just before the first
    profile, and the title says so. A short lead-in (the circle's 20 s) is kept."""
    from auvcover.report.plots import plot_distance_slope
    from auvcover.report.synthetic import circle_log

    kw = dict(radius_m=10.0, offset_m=5.0, depth_m=20.0, speed_mps=0.3, dt_s=0.5, noise_m=0.2)
    long = circle_log(laps=0.5, rng=np.random.default_rng(1), transit_s=600.0, **kw)
    # the transit has no profile: no distances before t = 600 s
    lead = np.asarray(long.t) < 600.0
    long.true_distance_m[lead] = np.nan
    long.distance_estimate_m[lead] = np.nan
    fig = plot_distance_slope(long, FigureConfig())
    lo, hi = fig.axes[0].get_xlim()
    end = float(long.t[-1])
    assert lo == pytest.approx(600.0 - 0.03 * (end - 600.0)) and hi > end
    assert "from t = 600 s" in fig.get_suptitle()
    short = circle_log(laps=1.1, rng=np.random.default_rng(1), transit_s=20.0, **kw)
    fig = plot_distance_slope(short, FigureConfig())
    assert fig.axes[0].get_xlim()[0] <= 0.0 and "from t" not in fig.get_suptitle()


def test_log_without_world_mesh_gets_every_other_figure(circle, tmp_path):
    """No mesh in the log and no world named: the world-free figures are written, the page
    and the terminal say which are missing and why, and the verdict still stands."""
    from auvcover.report.synthetic import write_log

    log_path = tmp_path / "bare.mcap"
    write_log(circle, log_path)
    out = tmp_path / "rep"
    res = _run(log_path, "-o", out)
    assert res.exit_code == 0, res.output
    written = sorted(p.stem for p in out.glob("*.png"))
    assert written == ["distance_slope", "error_histograms", "top_view", "view_3d"]
    doc = json.loads((out / "report.json").read_text())
    assert set(doc["missing_figures"]) == {"plan", "coverage_map", "view_3d_interactive"}
    why = doc["standoff_3d_m"]["reason"]
    assert why.startswith("cannot load synthetic:cylinder") and why.endswith("use --world")
    assert set(doc["missing_figures"].values()) == {why}
    assert "figure plan not drawn: cannot load synthetic:cylinder" in " ".join(res.output.split())
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "figure coverage_map not drawn" in page and "Interactive 3D view" not in page
    assert "<script" not in page  # no 3D view: no plotly.js either
    assert "Verdict: " in page


def test_verdict_block_shows_each_gate(circle_mcap, tmp_path):
    out = tmp_path / "rep"
    res = _run(
        circle_mcap,
        "-o",
        out,
        "-q",
        "--fail-if",
        "true_distance_error_m.max>10",
        "--fail-if",
        "coverage.fraction<1.01",
    )
    assert res.exit_code == 1
    doc = json.loads((out / "report.json").read_text())
    gates = doc["verdict"]["gates"]
    assert [g["failed"] for g in gates] == [False, True] and doc["verdict"]["passed"] is False
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "<td>coverage.fraction&lt;1.01</td>" in page and "<td>FAIL</td>" in page
    assert ">FAIL</span></h2>" in page


def test_report_json_has_the_prior_registration(circle, tmp_path):
    """``/safety/prior`` in the log: ``--json`` carries ``prior_registration`` (what the
    vehicle estimated, and the shift's error against the true drift as scoring), the
    terminal table its rows. By hand: the circle log's first 10 samples have no
    registration; the shift is the true drift est − true plus 0.1 m north; the misfit is
    0.02 m, 0.4 m (untrusted) over the last 40 samples."""
    import dataclasses

    from auvcover.report.html import headline_rows
    from auvcover.report.synthetic import write_log

    n = len(circle.t)
    drift = circle.est_pose[:, :3] - circle.true_pose[:, :3]
    shift = drift + [0.1, 0.0, 0.0]
    shift[:, 2] = 0.02
    misfit = np.full(n, 0.02)
    misfit[-40:] = 0.4
    misfit[:10] = np.nan
    log = dataclasses.replace(
        circle,
        prior_shift=shift,
        prior_shift_std_m=np.tile([0.05, 0.06, 0.01], (n, 1)),
        prior_misfit_m=misfit,
        prior_trusted=misfit < 0.3,
    )
    log_path = tmp_path / "prior.mcap"
    write_log(log, log_path)
    res = _run(log_path, "-o", tmp_path / "rep", "--json")
    assert res.exit_code == 0, res.output
    pr = json.loads(res.stdout)["prior_registration"]
    assert set(pr) == {
        "samples",
        "final_shift_m",
        "final_shift_std_m",
        "max_horizontal_shift_m",
        "misfit_m",
        "untrusted_fraction",
        "scoring",
    }
    assert pr["samples"] == n - 10
    # the log rounds to 0.1 mm
    assert pr["final_shift_m"] == pytest.approx(shift[-1].tolist(), abs=1e-4)
    assert pr["final_shift_std_m"] == pytest.approx([0.05, 0.06, 0.01])
    h = np.hypot(shift[10:, 0], shift[10:, 1]).max()
    assert pr["max_horizontal_shift_m"] == pytest.approx(h, abs=1e-4)
    assert pr["misfit_m"] == {"median": pytest.approx(0.02), "max": pytest.approx(0.4)}
    assert pr["untrusted_fraction"] == pytest.approx(40 / (n - 10))  # a uniform log rate
    sc = pr["scoring"]
    assert sc["shift_error_ne_m"] == pytest.approx([0.1, 0.0], abs=1e-4)
    assert sc["shift_error_h_m"] == pytest.approx(0.1, abs=1e-4)
    assert sc["shift_error_h_rms_m"] == pytest.approx(0.1, abs=1e-4)
    assert sc["nav_error_ne_m"] == pytest.approx(drift[-1, :2].tolist())
    assert "truth" in sc["definition"]
    for v in (*pr["final_shift_m"], pr["max_horizontal_shift_m"], *sc["nav_error_ne_m"]):
        assert math.isfinite(v)
    rows = dict(headline_rows(json.loads(res.stdout)))
    assert rows["time the prior was not trusted"] == f"{100 * 40 / (n - 10):.1f} %"
    assert rows["prior misfit [m]: median / max"] == "0.020 / 0.400"
    assert any(k.startswith("scoring (truth)") for k in rows)
