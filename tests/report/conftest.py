"""Shared synthetic inputs of the report tests: a cylinder world and a log circling it."""

from __future__ import annotations

import numpy as np
import pytest

from auvcover.report.synthetic import circle_log, cylinder_mesh, write_log


@pytest.fixture(scope="session")
def small_cylinder():
    """r = 10 m cylinder from 10 to 30 m depth, coarse faces (fast figures and glTF)."""
    return cylinder_mesh(10.0, 10.0, 30.0, 128, 40)


@pytest.fixture(scope="session")
def circle(small_cylinder):
    """1.1 laps at Ω = 5 m, 20 m depth, after a 20 s transit; 0.5 s log rate."""
    return circle_log(
        radius_m=10.0,
        offset_m=5.0,
        depth_m=20.0,
        laps=1.1,
        speed_mps=0.3,
        dt_s=0.5,
        noise_m=0.2,
        rng=np.random.default_rng(7),
        transit_s=20.0,
    )


@pytest.fixture(scope="session")
def circle_mcap(tmp_path_factory, circle, small_cylinder):
    path = tmp_path_factory.mktemp("logs") / "circle.mcap"
    write_log(circle, path, small_cylinder)
    return path
