"""Levels: Δλ, default band, explicit levels, validation (paper §5.1, Fig. 10)."""

from __future__ import annotations

import numpy as np
import pytest

from auvcover.errors import PlanningError
from auvcover.planning import PlanParams, delta_lambda, plan, select_levels, validate_params

from .helpers import cone


def test_delta_lambda_paper_values():
    # Ω = 5 m, α = 60°: 2·5·tan 30° = 5.7735 m
    assert delta_lambda(5.0, np.radians(60.0)) == pytest.approx(5.773503, abs=1e-6)
    assert delta_lambda(5.0, np.radians(60.0), overlap=0.25) == pytest.approx(4.330127, abs=1e-6)
    assert delta_lambda(1.5, np.radians(90.0)) == pytest.approx(3.0, abs=1e-9)


def test_default_band_from_summit_to_deepest_closed_level():
    levels, warns = select_levels(PlanParams(), (28.0, 40.0), lambda d: d < 39.0)
    # first level half a footprint under the summit, then Δλ deeper, deepest first
    assert levels.tolist() == pytest.approx([28.0 + 1.5 * 5.773503, 28.0 + 0.5 * 5.773503])
    assert warns == []


def test_top_bottom_band():
    levels, _ = select_levels(
        PlanParams(top_depth_m=30.0, bottom_depth_m=38.0, order="shallowest-first"),
        (28.0, 40.0),
        lambda d: True,
    )
    assert levels.tolist() == pytest.approx([30.0, 35.773503])


def test_levels_outside_data_warn_and_skip():
    levels, warns = select_levels(PlanParams(levels_m=(33.0, 45.0, 20.0)), (28.0, 40.0), bool)
    assert levels.tolist() == [33.0]
    assert len(warns) == 2 and "45" in warns[0] and "outside" in warns[0]


def test_no_level_left_fails_naming_flag():
    with pytest.raises(PlanningError) as exc:
        select_levels(PlanParams(levels_m=(45.0, 50.0)), (28.0, 40.0), bool)
    assert exc.value.where == "--levels-m"


@pytest.mark.parametrize(
    ("kw", "flag"),
    [
        ({"offset_m": 0.0}, "--offset-m"),
        ({"offset_m": -2.0}, "--offset-m"),
        ({"aperture_rad": 0.0}, "--aperture-deg"),
        ({"aperture_rad": float(np.pi)}, "--aperture-deg"),
        ({"overlap": 1.0}, "--overlap"),
        ({"overlap": -0.1}, "--overlap"),
        ({"order": "random"}, "--order"),
        ({"top_depth_m": 35.0, "bottom_depth_m": 30.0}, "--top-depth-m"),
    ],
)
def test_bad_parameters_name_the_flag(kw, flag):
    with pytest.raises(PlanningError) as exc:
        validate_params(PlanParams(**kw))
    assert exc.value.where == flag
    assert flag in str(exc.value)


def test_plan_reports_skipped_levels():
    p = plan(cone(), PlanParams(levels_m=(33.0, 50.0)))
    assert p.levels_m == (33.0,)
    assert any("50" in d and "outside" in d for d in p.dropped)
