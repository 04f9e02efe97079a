"""The package import graph keeps the layout of docs/design.md ("Layout"): the import-linter
contracts of pyproject.toml hold, and an import that breaks one fails them."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
LINT = Path(sys.executable).parent / "lint-imports"


def _lint(cwd: Path, pythonpath: Path | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    return subprocess.run(
        [str(LINT), "--no-cache", "--no-logo", "pyproject.toml"],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )


def test_contracts_are_kept():
    res = _lint(REPO)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "Contracts: 5 kept, 0 broken." in res.stdout


def test_a_map_that_imports_the_simulator_breaks_them(tmp_path):
    # a copy of the package where the local map takes its beams from the simulator again
    shutil.copytree(
        REPO / "auvcover", tmp_path / "auvcover", ignore=shutil.ignore_patterns("__pycache__")
    )
    shutil.copy(REPO / "pyproject.toml", tmp_path / "pyproject.toml")
    local_map = tmp_path / "auvcover" / "mapping" / "local_map.py"
    local_map.write_text(local_map.read_text() + "\nfrom ..sim.sonar import Sonar  # noqa: E402\n")
    res = _lint(tmp_path, pythonpath=tmp_path)
    assert res.returncode == 1, res.stdout + res.stderr
    out = " ".join(res.stdout.split())
    assert "Contracts: 3 kept, 2 broken." in out
    assert "the on-line stack never sees the simulator" in out
    assert "auvcover.mapping.local_map -> auvcover.sim.sonar" in out
