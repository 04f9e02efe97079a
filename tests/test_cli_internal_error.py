"""An unexpected exception (a bug) is one line, exit 70, no partial output (issue 11).

Faults are injected by replacing a library function with one that raises, in process
(CliRunner) and through the console entry point in a subprocess (``--debug`` handling).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from typer.testing import CliRunner

from auvcover.cli import app, internal_error_line
from auvcover.errors import EXIT_INTERNAL

REPO = Path(__file__).resolve().parents[1]
SEAMOUNT = str(REPO / "bathymetry" / "seamount.xyz")


def _boom(*args, **kwargs):
    raise ZeroDivisionError("injected fault\nsecond line")


def _lines(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if ln.strip()]


def test_exit_code_is_documented_70():
    assert EXIT_INTERNAL == 70
    assert "70" in (REPO / "docs" / "cli.md").read_text()


def test_plan_fault_is_one_line_exit_70_nothing_written(monkeypatch, tmp_path):
    import auvcover.planfile as export

    monkeypatch.delenv("AUVCOVER_DEBUG", raising=False)
    monkeypatch.setattr(export, "plan_file", _boom)
    out = tmp_path / "m.yaml"
    res = CliRunner().invoke(app, ["plan", SEAMOUNT, "-o", str(out), "-q"])
    assert res.exit_code == 70
    lines = _lines(res.output)
    assert len(lines) == 1, res.output
    assert lines[0].startswith("error: internal error in plan")
    assert "ZeroDivisionError: injected fault second line" in lines[0]
    assert "--debug" in lines[0] and "Traceback" not in res.output
    assert list(tmp_path.iterdir()) == []


def test_run_fault_mid_flight_leaves_no_log(monkeypatch, tmp_path):
    from auvcover.estimation import ProfileEstimator

    calls = {"n": 0}
    real = ProfileEstimator.update

    def flaky(self, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] > 20:  # after the log is open and the vehicle flies
            raise RuntimeError("estimator fault")
        return real(self, *args, **kwargs)

    monkeypatch.delenv("AUVCOVER_DEBUG", raising=False)
    monkeypatch.setattr(ProfileEstimator, "update", flaky)
    log = tmp_path / "log.mcap"
    res = CliRunner().invoke(
        app, ["run", str(REPO / "missions" / "c_object.yaml"), "-o", str(log), "-q"]
    )
    assert calls["n"] > 20
    assert res.exit_code == 70, res.output
    assert len(_lines(res.output)) == 1
    assert "internal error in run" in res.output and "RuntimeError: estimator fault" in res.output
    assert not log.exists()  # what was flown stays in log.mcap.part for `report --recover`


def test_known_errors_keep_their_codes(tmp_path):
    res = CliRunner().invoke(app, ["plan", str(tmp_path / "nope.xyz"), "-o", str(tmp_path / "m")])
    assert res.exit_code == 2 and "internal error" not in res.output


@pytest.mark.parametrize("how", ["env", "flag-before", "flag-after"])
def test_debug_shows_the_traceback(how, tmp_path):
    script = textwrap.dedent(
        """
        import sys
        import auvcover.planfile as export
        def boom(*a, **k):
            raise ZeroDivisionError("injected fault")
        export.plan_file = boom
        from auvcover.cli import entry
        sys.argv = ["auvcover"] + sys.argv[1:]
        entry()
        """
    )
    args = ["plan", SEAMOUNT, "-o", str(tmp_path / "m.yaml")]
    env = {"PATH": "/usr/bin:/bin", "MPLBACKEND": "Agg"}
    if how == "env":
        env["AUVCOVER_DEBUG"] = "1"
    elif how == "flag-before":
        args = ["--debug", *args]
    else:
        args = [*args, "--debug"]
    p = subprocess.run(
        [sys.executable, "-c", script, *args], capture_output=True, text=True, env=env
    )
    assert p.returncode == 70
    assert "Traceback" in p.stderr and "injected fault" in p.stderr
    assert p.stderr.strip().splitlines()[-1].startswith("error: internal error in plan")


def test_line_is_bounded_and_names_the_frame():
    try:
        raise ValueError("x" * 1000)
    except ValueError as exc:
        line = internal_error_line("report", exc)
    assert line.startswith("internal error in report: ValueError: xxx")
    assert len(line) < 450 and "\n" not in line
