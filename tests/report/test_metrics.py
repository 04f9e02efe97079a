"""Statistics against values computed by hand on a six-sample log."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcover.planning.types import CoveragePlan, Loop, PlanParams, Transit
from auvcover.recording.types import Event, MissionLog
from auvcover.report import metrics, report

NAN = math.nan


def _log() -> MissionLog:
    t = np.arange(6.0)
    pose = np.zeros((6, 4))
    pose[:, 0] = [0.0, 3.0, 3.0, 3.0, 3.0, 3.0]  # 3 m of transit north, then still
    pose[:, 1] = [0.0, 0.0, 1.0, 2.0, 3.0, 3.0]
    pose[:, 2] = 10.0
    offset = np.array([NAN, 5, 5, 5, 5, NAN])
    true_d = np.array([9.0, 4, 6, 5, 7, 9])
    est_d = np.array([NAN, 4.5, NAN, 5, 5.5, NAN])
    loop = Loop(
        depth_m=10.0,
        closed=True,
        contour=np.array([[0.0, 0], [1, 0], [1, 1], [0.0, 0]]),
        path=np.array([[0.0, 0], [2, 0], [2, 2], [0.0, 0]]),
        start=np.array([0.0, 0.0]),
        start_heading_rad=0.0,
        length_m=6.83,
    )
    plan = CoveragePlan(
        params=PlanParams(),
        delta_lambda_m=5.77,
        levels_m=(10.0,),
        loops=(loop,),
        transits=(Transit(np.zeros((2, 3)), "direct", 0.0),),
    )
    return MissionLog(
        t=t,
        true_pose=pose,
        est_pose=pose,
        offset_m=offset,
        distance_estimate_m=est_d,
        distance_error_m=offset - est_d,
        true_distance_m=true_d,
        true_distance_error_m=offset - true_d,
        slope_rad=np.radians([NAN, 10.0, -10.0, 0.0, 20.0, NAN]),
        clearance_m=np.array([8.0, 3.0, 5.0, 4.0, 6.0, 8.0]),
        behaviour=np.array(
            ["transit", "follow", "recovery", "follow", "follow", "surface"], dtype=object
        ),
        state=np.array(
            ["transit", "follow", "follow", "follow", "follow", "surface"], dtype=object
        ),
        loop_index=np.array([-1, 0, 0, 0, 0, -1]),
        events=[
            Event(1.5, "turn90"),
            Event(2.0, "recovery_start"),
            Event(2.9, "recovery_end"),
            Event(4.5, "loop_complete", {"loop": 0}),
        ],
        regions={},
        meta={"name": "hand"},
        plan=plan,
    )


def test_series_stats_by_hand():
    # true errors while following: 1, -1, 0, -2
    s = metrics.series_stats(np.array([NAN, 1.0, -1.0, 0.0, -2.0, NAN]))
    assert s["n"] == 4
    assert s["mean"] == pytest.approx(-0.5)
    assert s["rms"] == pytest.approx(math.sqrt(6.0 / 4.0))
    assert s["std"] == pytest.approx(math.sqrt(1.25))
    # |x| sorted 0, 1, 1, 2; linear 95th percentile at rank 2.85 → 1 + 0.85
    assert s["p95"] == pytest.approx(1.85)
    assert s["max"] == pytest.approx(2.0)


def test_series_stats_empty_is_none():
    s = metrics.series_stats(np.array([NAN, NAN]))
    assert s == {"n": 0, "mean": None, "rms": None, "std": None, "p95": None, "max": None}


def test_report_overall_statistics():
    doc = report(_log()).doc
    te = doc["true_distance_error_m"]
    assert te["n"] == 4 and te["mean"] == pytest.approx(-0.5) and te["max"] == pytest.approx(2.0)
    de = doc["distance_error_m"]  # 0.5, 0, -0.5
    assert de["n"] == 3
    assert de["mean"] == pytest.approx(0.0, abs=1e-12)
    assert de["rms"] == pytest.approx(math.sqrt(0.5 / 3.0))
    assert de["max"] == pytest.approx(0.5)
    sl = doc["slope_deg"]  # 10, -10, 0, 20
    assert sl["mean"] == pytest.approx(5.0)
    assert sl["rms"] == pytest.approx(math.sqrt(600.0 / 4.0))
    assert sl["max"] == pytest.approx(20.0)


def test_report_times_events_loops():
    doc = report(_log()).doc
    assert doc["time_per_behaviour_s"] == pytest.approx(
        {"transit": 1.0, "follow": 3.0, "recovery": 1.0, "surface": 1.0}
    )
    assert list(doc["time_per_behaviour_s"]) == ["transit", "follow", "recovery", "surface"]
    assert doc["time_per_state_s"] == pytest.approx({"transit": 1.0, "follow": 4.0, "surface": 1.0})
    assert doc["turn90_count"] == 1 and doc["recovery_count"] == 1
    assert doc["profile_lost_s"] == pytest.approx(1.0)  # sample 2: following, d̂ missing
    assert doc["clearance_m"]["min"] == pytest.approx(3.0)
    assert doc["mission"]["duration_s"] == pytest.approx(6.0)
    assert doc["mission"]["completed_loops"] == 1
    (lp,) = doc["per_loop"]
    assert lp["completed"] and lp["duration_s"] == pytest.approx(4.0)
    assert lp["t_start_s"] == pytest.approx(1.0) and lp["t_end_s"] == pytest.approx(5.0)
    assert lp["length_m"] == pytest.approx(3.0)  # east 0 → 3 during the loop
    assert lp["turn90_count"] == 1 and lp["recovery_count"] == 1
    assert lp["true_distance_error_m"]["rms"] == pytest.approx(math.sqrt(1.5))
    assert doc["transits"]["durations_s"] == pytest.approx([1.0])
    assert doc["transits"]["segments"][0]["length_m"] == pytest.approx(3.0)  # pose 0 → pose 1
    follow = doc["per_behaviour"]["follow"]  # samples 1, 3, 4: true errors 1, 0, -2
    assert follow["time_s"] == pytest.approx(3.0)
    assert follow["true_distance_error_m"]["mean"] == pytest.approx(-1.0 / 3.0)
    assert doc["per_behaviour"]["transit"]["true_distance_error_m"]["n"] == 0
    assert doc["coverage_fraction"] is None and "reason" in doc["coverage"]


def test_runs_and_durations():
    assert metrics.runs(np.array(["a", "a", "b", "a"])) == [("a", 0, 2), ("b", 2, 3), ("a", 3, 4)]
    assert metrics.sample_durations(np.array([0.0, 0.5, 1.5])) == pytest.approx([0.5, 1.0, 0.75])
