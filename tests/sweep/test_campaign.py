"""Running campaigns: rows, resume, a crashing run, determinism across worker counts,
planned worlds, the reproduce command (issue 12)."""

from __future__ import annotations

import json
import shlex
import socket
import warnings

import pytest
from typer.testing import CliRunner

from auvcover.cli import app
from auvcover.errors import SweepError
from auvcover.sweep import engine, run_campaign, write_outputs
from auvcover.sweep.campaign import connect
from auvcover.sweep.table import WALL_CLOCK_COLUMNS, ResultsTable


def _strip(rows):
    return [{k: v for k, v in r.items() if k not in WALL_CLOCK_COLUMNS} for r in rows]


def test_rows_of_a_campaign(tiny, client):
    c = tiny(seeds="0-1", sets=["current.gust_mps=0,0.1"])
    res = run_campaign(c, client=client)
    assert res.ran == 4 and res.skipped == 0
    rows = res.rows
    assert [r["index"] for r in rows] == [0, 1, 2, 3]
    assert [r["current.gust_mps"] for r in rows] == ["0", "0", "0.1", "0.1"]
    assert [r["seed"] for r in rows] == [0, 1, 0, 1]
    for r in rows:
        assert r["error"] == ""
        assert r["sim_time_s"] == pytest.approx(8.0)
        assert r["reason"] == "duration_limit" and r["aborted"] is True
        assert r["min_clearance_m"] > 0
        for k in engine.RESULT_FIELDS:
            assert k in r or f"mission_{k}" in r
        assert {"true_rms_m", "true_p95_m", "true_max_m", "recovery_s"} <= set(r)
    # the gust changes what the vehicle does; seeds change it too
    assert len({r["log_bytes"] for r in rows}) > 1
    table = ResultsTable(c.out_dir)
    table.load()
    assert len(table.rows) == 4
    csv = (c.out_dir / "runs.csv").read_text().splitlines()
    assert len(csv) == 5 and '"run_id"' in csv[0]


def test_a_crashing_run_is_a_row_with_its_error(tiny, client, monkeypatch):
    real = engine._simulate

    def faulty(mission, log_path, seed, duration_s):
        if seed == 1:
            raise RuntimeError("injected fault")
        return real(mission, log_path, seed, duration_s)

    monkeypatch.setattr(engine, "_simulate", faulty)
    c = tiny(seeds="0-2")
    res = run_campaign(c, client=client)
    errors = [r["error"] for r in res.rows]
    assert errors == ["", "RuntimeError: injected fault", ""]
    assert res.rows[1]["sim_time_s"] is None
    assert res.rows[1]["command"] == c.runs[1].command
    out = write_outputs(c, res)
    assert out.summary["error_runs"] == 1 and out.summary["runs"] == 3
    assert out.summary["failures"][0]["why"] == "error: RuntimeError: injected fault"
    page = out.html_path.read_text()
    assert "injected fault" in page and "--seed 1" in page


def test_resume_skips_finished_rows(tiny, client, monkeypatch):
    c = tiny(seeds="0-2")
    first = run_campaign(c, client=client)
    # an interrupted campaign: one row missing, one an error
    table = ResultsTable(c.out_dir, c.param_keys)
    table.load()
    kept = dict(table.rows[c.runs[0].run_id])
    del table.rows[c.runs[1].run_id]
    table.rows[c.runs[2].run_id] = engine.error_row(c.runs[2], "KilledWorker: lost")
    table._dirty = True
    table.flush(force=True)
    flown = []
    real = engine._simulate

    def counting(mission, log_path, seed, duration_s):
        flown.append(seed)
        return real(mission, log_path, seed, duration_s)

    monkeypatch.setattr(engine, "_simulate", counting)
    with pytest.raises(SweepError, match="--resume"):
        run_campaign(c, client=client)
    res = run_campaign(c, client=client, resume=True)
    assert sorted(flown) == [1, 2]
    assert (res.ran, res.skipped) == (2, 1)
    assert res.rows[0] == kept
    assert _strip(res.rows) == _strip(first.rows)
    # nothing left: no run flown
    flown.clear()
    again = run_campaign(c, client=client, resume=True)
    assert flown == [] and again.ran == 0
    # another campaign in the same folder is refused
    other = tiny(seeds="5")
    with pytest.raises(SweepError, match="another campaign"):
        run_campaign(other, client=client, resume=True)


def test_planned_world_campaign(tiny, client):
    c = tiny(
        missions=[], worlds=["builtin:pier"], plan_sets=["offset_m=3,4"], seeds="0", duration_s=6.0
    )
    res = run_campaign(c, client=client)
    assert [r["plan.offset_m"] for r in res.rows] == ["3", "4"]
    assert all(r["error"] == "" for r in res.rows), [r["error"] for r in res.rows]
    for r in res.rows:
        assert (c.out_dir / "worlds" / f"pier_offset_m={r['plan.offset_m']}.yaml").is_file()
        assert f"--offset-m {r['plan.offset_m']}" in r["plan_command"]
    # a plan that fails makes error rows, the campaign goes on
    bad = tiny(
        missions=[], worlds=["builtin:pier"], plan_sets=["levels_m=[300]"], seeds="0-1", out="bad"
    )
    rows = run_campaign(bad, client=client).rows
    assert len(rows) == 2 and all(r["error"].startswith("plan: ") for r in rows)


def test_reproduce_command_gives_the_same_run(tiny, client, tmp_path, monkeypatch):
    c = tiny(seeds="3", sets=["current.gust_mps=0.08"], duration_s=12.0)
    (row,) = run_campaign(c, client=client).rows
    args = shlex.split(row["command"])
    assert args[:2] == ["auvcover", "run"]
    args[args.index("-o") + 1] = str(tmp_path / "again.mcap")
    res = CliRunner().invoke(app, [*args[1:], "--json"])
    assert res.exit_code == 3, res.output  # aborted: the --duration-s limit
    doc = json.loads(res.stdout)
    for k in (
        "rms_true_error_m",
        "max_true_error_m",
        "near_misses",
        "min_clearance_m",
        "log_bytes",
    ):
        assert doc[k] == row[k], k


def test_same_table_for_one_and_two_worker_processes(tiny):
    """Worker processes (the default local cluster): the table does not depend on how many."""
    c1 = tiny(seeds="0-3", sets=["current.gust_mps=0,0.1"], out="w1", duration_s=6.0)
    c2 = tiny(seeds="0-3", sets=["current.gust_mps=0,0.1"], out="w2", duration_s=6.0)
    r1 = run_campaign(c1, workers=1).rows
    r2 = run_campaign(c2, workers=2).rows
    assert len(r1) == 8
    s1, s2 = _strip(r1), _strip(r2)
    for a, b in zip(s1, s2, strict=True):
        a.pop("log"), b.pop("log")
    assert s1 == s2
    assert len({r["log_bytes"] for r in r1}) > 1


def test_generated_worlds(tiny, client):
    """The generate: path with the real generator: write the .ply, plan it, fly it."""
    c = tiny(missions=[], worlds=["generate:reef:0-1"], seeds="0", duration_s=6.0)
    assert [r.world.label for r in c.runs] == ["reef-0000", "reef-0001"]
    rows = run_campaign(c, client=client).rows
    assert [r["error"] for r in rows] == ["", ""]
    assert [r["world_seed"] for r in rows] == [0, 1]
    assert (c.out_dir / "worlds/reef-0001.ply").is_file()
    assert rows[1]["plan_command"].startswith("auvcover world generate reef --seed 1 -o ")
    assert rows[0]["sim_time_s"] == pytest.approx(6.0)


def test_ctrl_c_keeps_the_finished_rows(tiny, client):
    c = tiny(seeds="0-3", duration_s=5.0)

    def interrupt(done, todo, row):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(c, client=client, progress=interrupt)
    table = ResultsTable(c.out_dir)
    table.load()
    assert len(table.rows) == 2
    assert all(r["error"] == "" for r in table.rows.values())
    res = run_campaign(c, client=client, resume=True)
    assert (res.ran, res.skipped) == (2, 2)
    assert [r["seed"] for r in res.rows] == [0, 1, 2, 3]


def test_a_second_local_cluster_at_once_does_not_warn_of_a_taken_port():
    """Two sweeps at once (a CI script's parallel jobs): the scheduler's HTTP routes take
    any free port, not Dask's default 8787, so the second one prints no port warning."""
    held = socket.socket()
    held.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        held.bind(("", 8787))
        held.listen()
    except OSError:
        pass  # 8787 is taken already: the same case
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            client, cluster = connect(workers=1)
            try:
                assert client.submit(sum, [1, 2]).result(timeout=60) == 3
            finally:
                client.close()
                cluster.close()
        said = [str(w.message) for w in caught if "already in use" in str(w.message)]
        assert said == []
    finally:
        held.close()
