"""The campaign summary, its gates and sweep.html, on hand-made rows (issue 12)."""

from __future__ import annotations

import math

import pytest

from auvcover.errors import ReportError
from auvcover.report import evaluate_gates
from auvcover.sweep.html import render_sweep_html
from auvcover.sweep.summary import summarize


def _row(i, gust, **kw):
    row = {
        "index": i,
        "run_id": f"w|g={gust}|seed={i}",
        "world_group": "w",
        "current.gust_mps": gust,
        "error": "",
        "completed": True,
        "aborted": False,
        "reason": "completed",
        "completed_loops": 2,
        "planned_loops": 2,
        "collisions": 0,
        "near_misses": 0,
        "sim_time_s": 1800.0,
        "follow_samples": 100,
        "true_rms_m": 0.3,
        "true_p95_m": 0.5,
        "true_max_m": 1.0,
        "min_clearance_m": 2.0,
        "recovery_s": 10.0,
        "command": f"auvcover run m.yaml --seed {i}",
        "plan_command": "",
    }
    row.update(kw)
    return row


ROWS = [
    _row(0, "0"),
    _row(1, "0", near_misses=2, true_rms_m=0.4, follow_samples=300, true_max_m=2.5),
    _row(
        2,
        "0.1",
        collisions=1,
        near_misses=1,
        aborted=True,
        completed=False,
        reason="mission_timeout",
        completed_loops=1,
        min_clearance_m=-0.1,
    ),
    {**_row(3, "0.1"), "error": "RuntimeError: boom", "completed": None, "sim_time_s": None},
]


def test_summary_figures():
    doc = summarize(ROWS, ["current.gust_mps"])
    assert (doc["runs"], doc["error_runs"], doc["completed_runs"]) == (4, 1, 2)
    assert doc["completion_pct"] == pytest.approx(200.0 / 3.0)
    assert doc["loop_completion_pct"] == pytest.approx(100.0 * 5 / 6)
    assert (doc["collision_runs"], doc["collisions"]) == (1, 1)
    assert (doc["near_miss_runs"], doc["near_misses"]) == (2, 3)
    assert doc["sim_time_h"] == pytest.approx(1.5)
    assert doc["near_misses_per_hour"] == pytest.approx(2.0)
    # pooled over samples: (100·0.09 + 300·0.16 + 100·0.09) / 500
    assert doc["true_rms_pooled_m"] == pytest.approx(math.sqrt((9 + 48 + 9) / 500))
    assert doc["true_max_m"]["max"] == 2.5 and doc["true_max_m"]["median"] == 1.0
    assert doc["min_clearance_m"]["min"] == -0.1
    assert doc["near_misses_per_run"]["mean"] == pytest.approx(1.0)
    (group,) = doc["by_parameter"]
    assert group["key"] == "current.gust_mps"
    assert [v["value"] for v in group["values"]] == ["0", "0.1"]
    assert [v["runs"] for v in group["values"]] == [2, 2]
    assert [v["collision_runs"] for v in group["values"]] == [0, 1]
    whys = {f["run_id"]: f["why"] for f in doc["failures"]}
    assert whys == {
        "w|g=0.1|seed=2": "aborted: mission_timeout; 1 collision(s)",
        "w|g=0.1|seed=3": "error: RuntimeError: boom",
    }


def test_gates_on_the_summary():
    doc = summarize(ROWS, ["current.gust_mps"])
    res = evaluate_gates(
        doc,
        ["collision_runs>0", "true_max_m.max>3", "by_parameter.0.values.0.collision_runs>0"],
    )
    assert [r.failed for r in res] == [True, False, False]
    assert res[0].value == 1
    with pytest.raises(ReportError, match="unknown key 'collisions_runs'"):
        evaluate_gates(doc, ["collisions_runs>0"])


def test_duration_limit_is_not_a_failure():
    rows = [_row(0, "0", aborted=True, completed=False, reason="duration_limit")]
    assert summarize(rows, [])["failures"] == []


def test_page_has_distributions_and_failures():
    doc = summarize(ROWS, ["current.gust_mps"])
    page = render_sweep_html(doc, ROWS)
    assert page.count("data:image/png;base64,") == 1  # one parameter: one figure
    assert "By current.gust_mps" in page
    assert "auvcover run m.yaml --seed 3" in page and "RuntimeError: boom" in page
    assert "Failures (2)" in page


def test_many_groups_wrap_to_fewer_panels_a_row_not_a_shrunk_figure():
    from auvcover.report.sweep_plots import plot_distributions
    from auvcover.sweep.html import DISTRIBUTIONS

    def groups(n):
        return {f"g{i}": {k: [0.1 * i, 0.2 * i] for k, _ in DISTRIBUTIONS} for i in range(n)}

    few = plot_distributions("p", groups(3), DISTRIBUTIONS)
    many = plot_distributions("world_group", groups(9), DISTRIBUTIONS)
    # a few boxes: four panels a row, as before
    assert few.axes[0].get_subplotspec().get_gridspec().ncols == 4
    # nine boxes a panel: two a row, and the figure no wider than the page's 13.5 in (four
    # panels of 6.55 in were 26.2 in, shown at half size with 3.5-point tick labels)
    assert many.axes[0].get_subplotspec().get_gridspec().ncols == 2
    assert many.get_size_inches()[0] <= 13.5
