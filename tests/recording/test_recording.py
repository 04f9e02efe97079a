"""MCAP recording: round trip, determinism, interruption and crash recovery, bad files."""

from __future__ import annotations

import hashlib
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from auvcover.errors import RecordingError
from auvcover.recording import Recorder, RecorderOptions, part_path, read_log
from auvcover.recording import registry as reg


@dataclass(frozen=True)
class _Est:
    a: float
    b: float
    d: float
    n: int
    detected: bool
    t_newest: float


def _write(path: Path, n: int = 50, chunk_size: int = 1 << 20) -> Path:
    with Recorder(path, RecorderOptions(chunk_size=chunk_size)) as rec:
        rec.meta({"name": "t", "type": "coverage", "seed": 3, "dt_s": 0.1, "plan": None})
        for k in range(n):
            t = 0.2 * k
            eta = np.array([k * 0.1, 2.0, 10.0, 0.01 * k])
            rec.telemetry(
                t,
                eta,
                eta + 0.05,
                {
                    "offset_m": 5.0,
                    "d_m": 5.1,
                    "e_hf_m": -0.1,
                    "slope_rad": 0.02,
                    "true_d_m": 4.9 + 0.001 * k,
                    "true_e_m": 0.1,
                    "clearance_m": math.nan,
                },
                {"behaviour": "follow", "state": "follow", "loop": 0, "lap": 0},
            )
            rec.estimates(
                t,
                {
                    "front": _Est(0.1, 5.0, 5.1, 12, True, t),
                    "right": _Est(math.nan, math.nan, math.nan, 0, False, math.nan),
                },
            )
            rec.beams(
                np.array([t, t + 0.04, t + 0.08]),
                np.radians([10.0, 11.8, 10.0]),
                np.array([5.0, math.nan, 6.0]),
                "horizontal",
                (0.5, -0.3),
                20.0,
            )
            if k % 10 == 0:
                rec.map_cloud(t, np.random.default_rng(k).random((30, 3)))
        rec.event(3.0, "turn90", {"right_d_m": 4.2})
    return path


def test_round_trip(tmp_path):
    path = _write(tmp_path / "a.mcap")
    assert not part_path(path).exists()
    log = read_log(path)
    assert len(log.t) == 50
    assert log.t[1] == pytest.approx(0.2)
    np.testing.assert_allclose(log.true_pose[10], [1.0, 2.0, 10.0, 0.1], atol=1e-9)
    np.testing.assert_allclose(log.est_pose[10], [1.05, 2.05, 10.05, 0.15], atol=1e-9)
    assert log.true_distance_m[20] == pytest.approx(4.92)
    assert np.isnan(log.clearance_m).all()
    assert log.behaviour[0] == "follow" and log.loop_index[5] == 0
    assert [e.kind for e in log.events] == ["turn90"]
    assert log.events[0].detail == {"right_d_m": 4.2}
    assert set(log.regions) == {"front", "right"}
    assert log.regions["front"].d[0] == pytest.approx(5.1)
    assert not log.regions["right"].detected.any()
    assert log.meta["seed"] == 3 and log.meta["format"] == "auvcover/log/1"
    # foxglove schemas and JSON channels as registered
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    topics = {c.topic: c for c in summary.channels.values()}
    assert summary.schemas[topics[reg.TRUTH_POSE].schema_id].name == "foxglove.PoseInFrame"
    assert summary.schemas[topics[reg.SONAR].schema_id].name == "foxglove.LaserScan"
    assert topics[reg.ERRORS].message_encoding == "json"
    # the sweep reversal at the third beam splits each batch into two scans
    assert summary.statistics.channel_message_counts[topics[reg.SONAR].id] == 100


def test_a_log_without_the_prior_channel_reads_with_nan_arrays(tmp_path):
    """A log without ``/safety/prior`` (no prior on board, or older than the channel)."""
    log = read_log(_write(tmp_path / "a.mcap"))
    assert log.prior_shift.shape == log.prior_shift_std_m.shape == (50, 3)
    assert np.isnan(log.prior_shift).all() and np.isnan(log.prior_shift_std_m).all()
    assert log.prior_misfit_m.shape == (50,) and np.isnan(log.prior_misfit_m).all()
    assert log.prior_trusted.dtype == bool and not log.prior_trusted.any()


def test_prior_registration_round_trip_aligned_with_the_telemetry(tmp_path):
    """``/safety/prior`` as registered (schema ``auvcover.PriorRegistration``), read back at
    the telemetry's stamps: NaN where a sample has none, a stamp without telemetry dropped."""
    path = tmp_path / "p.mcap"
    eta = np.array([1.0, 2.0, 10.0, 0.0])
    with Recorder(path) as rec:
        rec.meta({"name": "t", "type": "coverage", "seed": 3, "dt_s": 0.1, "plan": None})
        for k in range(4):
            t = 0.5 * k
            rec.telemetry(t, eta, eta, {"offset_m": 5.0}, {"state": "follow"})
            if k != 2:
                rec.prior_registration(
                    t,
                    np.array([0.1 * k, -0.2, 0.012345]),
                    np.array([0.05, 1.0, math.nan]),
                    0.02 * k,
                    k < 3,
                )
        rec.prior_registration(0.75, np.zeros(3), np.ones(3), 0.0, True)  # no telemetry then
    log = read_log(path)
    np.testing.assert_allclose(
        log.prior_shift[[0, 1, 3]], [[0.0, -0.2, 0.0123], [0.1, -0.2, 0.0123], [0.3, -0.2, 0.0123]]
    )
    assert np.isnan(log.prior_shift[2]).all() and np.isnan(log.prior_misfit_m[2])
    np.testing.assert_allclose(log.prior_shift_std_m[3], [0.05, 1.0, math.nan])  # NaN → null
    np.testing.assert_allclose(log.prior_misfit_m[[0, 1, 3]], [0.0, 0.02, 0.06])
    assert log.prior_trusted.tolist() == [True, True, False, False]
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    ch = next(c for c in summary.channels.values() if c.topic == reg.PRIOR)
    assert summary.schemas[ch.schema_id].name == "auvcover.PriorRegistration"
    assert ch.message_encoding == "json"
    assert set(reg.json_schema("auvcover.PriorRegistration")["required"]) == {
        "shift_n_m",
        "shift_e_m",
        "shift_d_m",
        "shift_std_m",
        "misfit_m",
        "trusted",
    }


def test_byte_identical(tmp_path):
    a = _write(tmp_path / "a.mcap").read_bytes()
    b = _write(tmp_path / "b.mcap").read_bytes()
    assert hashlib.sha256(a).hexdigest() == hashlib.sha256(b).hexdigest()


def test_keyboard_interrupt_leaves_a_valid_final_file(tmp_path):
    path = tmp_path / "k.mcap"
    with pytest.raises(KeyboardInterrupt):
        with Recorder(path) as rec:
            rec.meta({"name": "t", "type": "coverage", "seed": 0, "dt_s": 0.1})
            rec.event(1.0, "loop_start", {})
            raise KeyboardInterrupt
    assert path.exists() and not part_path(path).exists()
    assert [e.kind for e in read_log(path).events] == ["loop_start"]


def test_other_error_keeps_finished_part(tmp_path):
    path = tmp_path / "e.mcap"
    with pytest.raises(RuntimeError):
        with Recorder(path) as rec:
            rec.meta({"name": "t", "type": "coverage", "seed": 0, "dt_s": 0.1})
            raise RuntimeError("boom")
    assert not path.exists()
    assert read_log(part_path(path)).meta["name"] == "t"


def test_bad_files(tmp_path):
    with pytest.raises(RecordingError, match="not found"):
        read_log(tmp_path / "missing.mcap")
    (tmp_path / "x.mcap").write_text("hello")
    with pytest.raises(RecordingError, match="not an MCAP"):
        read_log(tmp_path / "x.mcap")
    good = _write(tmp_path / "g.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(good[: len(good) // 2])
    with pytest.raises(RecordingError, match="truncated"):
        read_log(cut)
    # a foreign MCAP (no auvcover /meta)
    from mcap.writer import Writer

    foreign = tmp_path / "f.mcap"
    with open(foreign, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("x", "jsonschema", b"{}")
        cid = w.register_channel("/x", "json", sid)
        w.add_message(cid, log_time=0, data=b"{}", publish_time=0)
        w.finish()
    with pytest.raises(RecordingError, match="not an auvcover log"):
        read_log(foreign)


_CRASH_SCRIPT = r"""
import sys, time, numpy as np
from auvcover.recording import Recorder, RecorderOptions
rec = Recorder(sys.argv[1], RecorderOptions(chunk_size=4096))
rec.meta({"name": "crash", "type": "coverage", "seed": 0, "dt_s": 0.1})
for k in range(2000):
    eta = np.array([k * 0.1, 0.0, 5.0, 0.0])
    rec.telemetry(0.2 * k, eta, eta, {"offset_m": 5.0, "d_m": 5.0, "e_hf_m": 0.0,
        "slope_rad": 0.0, "true_d_m": 5.0, "true_e_m": 0.0, "clearance_m": 3.0},
        {"behaviour": "follow", "state": "follow", "loop": 0, "lap": 0})
print("ready", flush=True)
time.sleep(60)
"""


def test_sigkill_leaves_recoverable_chunks(tmp_path):
    path = tmp_path / "crash.mcap"
    proc = subprocess.Popen(
        [sys.executable, "-c", _CRASH_SCRIPT, str(path)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout.readline().strip() == "ready"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    part = part_path(path)
    assert part.exists() and not path.exists()
    with pytest.raises(RecordingError, match="truncated"):
        read_log(part)
    log = read_log(part, recover=True)
    # 2000 samples written; all but the unfinished last chunk are recoverable (that chunk may
    # hold only the tracks' newest pieces, written after a second's samples)
    assert 1500 <= len(log.t) <= 2000
    np.testing.assert_allclose(np.diff(log.t), 0.2, atol=1e-9)
    assert log.true_pose[100, 0] == pytest.approx(10.0)
    time.sleep(0)


def test_chunk_reader_matches_mcap_reader(tmp_path):
    """read_log's own chunk scan (many small chunks here) gives what mcap's record-by-record
    reader gives, and every message of the channels asked for."""
    from auvcover.recording import iter_log_messages

    path = _write(tmp_path / "c.mcap", n=120, chunk_size=2048)
    fast, slow = read_log(path), read_log(path, recover=True)
    assert len(fast.t) == 120
    for key in ("t", "true_pose", "est_pose", "true_distance_m", "loop_index"):
        np.testing.assert_array_equal(getattr(fast, key), getattr(slow, key))
    np.testing.assert_array_equal(fast.regions["front"].d, slow.regions["front"].d)
    with open(path, "rb") as f:
        ref = [(ch.topic, m.log_time) for _, ch, m in make_reader(f).iter_messages([reg.ERRORS])]
    got = [(topic, ns) for topic, ns, _ in iter_log_messages(path, [reg.ERRORS])]
    assert sorted(got) == sorted(ref) and len(got) == 120
