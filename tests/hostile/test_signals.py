"""SIGTERM stops ``auvcover run`` exactly like Ctrl-C (exit 130, a valid MCAP); after SIGKILL
the ``.part`` left behind becomes a valid MCAP through ``auvcover recover`` (issue 17)."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from auvcover.recording import read_log, verify_log

EXE = Path(sys.executable).parent / "auvcover"


def _start_run(mission: Path, log: Path) -> subprocess.Popen:
    """Start a long run (50 laps of the pool) and return once its log holds complete chunks
    (the writer streams a chunk's compressed bytes: the first 1 MiB chunk is about 130 kB)."""
    proc = subprocess.Popen(
        [str(EXE), "run", str(mission), "-o", str(log), "-q", "--set", "executor.laps=50"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    part = log.with_name(log.name + ".part")
    for _ in range(2400):  # the log is opened once the world is loaded (a few s)
        if part.exists() and part.stat().st_size > 300_000:
            return proc
        if proc.poll() is not None:
            pytest.fail(f"the run ended before its log grew: {proc.communicate()}")
        time.sleep(0.05)
    proc.kill()
    pytest.fail("the run did not start writing its log")


def _valid_mcap(path: Path) -> int:
    """Messages of a valid, indexed MCAP read by the independent ``mcap`` reader."""
    with open(path, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None and summary.chunk_indexes
        n = sum(1 for _ in reader.iter_messages())
    assert n == summary.statistics.message_count
    return n


@pytest.mark.skipif(not EXE.exists(), reason="console script not installed")
def test_sigterm_exits_130_with_a_valid_mcap(pool_dir, tmp_path):
    log = tmp_path / "log.mcap"
    proc = _start_run(pool_dir / "m.yaml", log)
    proc.send_signal(signal.SIGTERM)
    _out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert not log.with_name("log.mcap.part").exists()
    assert _valid_mcap(log) > 0
    verify_log(log)
    assert len(read_log(log).t) > 0


@pytest.mark.skipif(not EXE.exists(), reason="console script not installed")
def test_sigkill_part_is_recovered_into_a_valid_mcap(pool_dir, tmp_path):
    log = tmp_path / "log.mcap"
    proc = _start_run(pool_dir / "m.yaml", log)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    part = log.with_name("log.mcap.part")
    assert part.exists() and not log.exists()
    res = subprocess.run(
        [str(EXE), "recover", str(part), "-o", str(log)], capture_output=True, text=True
    )
    assert res.returncode == 0, res.stderr
    assert _valid_mcap(log) > 0
    assert len(read_log(log).t) > 0
