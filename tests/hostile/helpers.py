"""Running one hostile case through the CLI and checking the promise: exit 2, one line."""

from __future__ import annotations

from pathlib import Path

import yaml
from typer.testing import CliRunner

from auvcover.cli import app


def cli(args: list[str]) -> tuple[int, str]:
    """(exit code, stderr) of ``auvcover ARGS`` run in-process."""
    res = CliRunner().invoke(app, [str(a) for a in args])
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        raise res.exception
    return res.exit_code, res.stderr


def refused(args: list[str], needle: str, code: int = 2) -> str:
    """Assert the command exits ``code`` with one line on stderr containing ``needle``."""
    rc, err = cli(args)
    lines = err.strip().splitlines()
    assert rc == code, err
    assert len(lines) == 1, err
    assert "Traceback" not in err and "internal error" not in err, err
    assert needle in err, err
    return err


def write_mission(folder: Path, data: dict, name: str = "bad.yaml") -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
