"""`auvcover demo -o DIR`: plan → run → report on the seamount, in a temporary folder."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from auvcover.cli import app


def test_demo_produces_the_report(tmp_path):
    out = tmp_path / "demo"
    res = CliRunner().invoke(app, ["demo", "-o", str(out), "--json"])
    assert res.exit_code == 0, res.output
    html = out / "report" / "report.html"
    summary = json.loads(res.stdout)  # stdout is the JSON document and nothing else
    assert summary["report_html"] == str(html) and summary["log"] == str(out / "log.mcap")
    assert summary["run"]["completed_loops"] == summary["run"]["planned_loops"] == 2
    assert summary["run"]["collisions"] == 0
    for name in (
        "mission.yaml",
        "plan.png",
        "log.mcap",
        "report/report.json",
        "report/coverage_map.png",
    ):
        assert (out / name).is_file(), name
    doc = json.loads((out / "report" / "report.json").read_text())
    assert doc["mission"]["planned_loops"] == 2
    assert [round(lp["depth_m"]) for lp in doc["per_loop"]] == [33, 31]
    assert doc["mission"]["world_mesh"] == "embedded in the log"
    assert doc["true_distance_error_m"]["n"] > 100
    assert 0.0 < doc["true_distance_error_m"]["rms"] < 5.0
    assert 0.0 < doc["coverage_fraction"] <= 1.0
    assert 0.0 <= doc["overhead_survey"]["fraction"] <= 1.0
    # the planned band: levels 33 and 31 m ± Ω·tan 30°
    assert doc["coverage"]["band_m"][0] == pytest.approx(31.0 - 5.0 * 3**-0.5)
