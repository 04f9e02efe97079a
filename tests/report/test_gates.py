"""--fail-if expressions: parsing, passing and failing gates, bad keys."""

from __future__ import annotations

import pytest

from auvcover.errors import EXIT_BAD_INPUT, ReportError
from auvcover.report.gates import evaluate_gates, parse_gate

DOC = {
    "true_distance_error_m": {"rms": 0.4, "max": 1.2},
    "coverage_fraction": 0.93,
    "per_loop": [
        {"completed": True, "duration_s": 300.0},
        {"completed": False, "duration_s": 10.0},
    ],
    "distance_error_m": {"max": None},
}


@pytest.mark.parametrize(
    ("expr", "failed"),
    [
        ("true_distance_error_m.max>1.5", False),
        ("true_distance_error_m.max>1.0", True),
        ("true_distance_error_m.max >= 1.2", True),
        ("true_distance_error_m.rms<0.4", False),
        ("true_distance_error_m.rms<=0.4", True),
        ("coverage_fraction<0.9", False),
        ("coverage_fraction!=0.93", False),
        ("coverage_fraction==0.93", True),
        ("per_loop.0.completed==false", False),
        ("per_loop.1.completed==false", True),
        ("per_loop.-1.duration_s<60", True),
    ],
)
def test_gate_outcomes(expr, failed):
    (res,) = evaluate_gates(DOC, [expr])
    assert res.failed is failed
    assert res.gate.expr == expr


def test_parse():
    g = parse_gate(" true_distance_error_m.max > 1.5 ")
    assert (g.key, g.op, g.threshold) == ("true_distance_error_m.max", ">", 1.5)
    assert parse_gate("a.b==TRUE").threshold is True


@pytest.mark.parametrize(
    ("expr", "fragment"),
    [
        ("true_distance_error_m.maxx>1", "no 'maxx' in true_distance_error_m"),
        ("nope>1", "no 'nope' in the top level"),
        ("per_loop.5.completed==true", "no '5' in per_loop"),
        ("true_distance_error_m>1", "not a number"),
        ("distance_error_m.max>1", "no value"),
        ("coverage_fraction=>1", "expected KEY OP VALUE"),
        ("coverage_fraction>abc", "not a number"),
        ("coverage_fraction>nan", "not finite"),
        ("per_loop.0.completed>true", "compare true/false with == or !="),
        ("coverage_fraction==true", "not true/false"),
    ],
)
def test_bad_gates_are_bad_input(expr, fragment):
    with pytest.raises(ReportError) as exc:
        evaluate_gates(DOC, [expr])
    assert fragment in str(exc.value)
    assert exc.value.exit_code == EXIT_BAD_INPUT
    assert "--fail-if" in str(exc.value)
