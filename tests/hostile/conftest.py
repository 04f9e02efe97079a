"""Hostile-input tests (issue 17): a corpus of generated bad inputs, run through the CLI, and
property-based fuzzing of the readers with hypothesis.

Profiles: the default (``ci``) keeps the fuzz tests to a few seconds in total; the long one
tries many more inputs::

    HYPOTHESIS_PROFILE=long MPLBACKEND=Agg pytest tests/hostile
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, settings

from auvcover.recording import Recorder, RecorderOptions

REPO = Path(__file__).resolve().parents[2]

_common = {"suppress_health_check": [HealthCheck.too_slow, HealthCheck.function_scoped_fixture]}
# no deadline in CI (a loaded runner must not fail a test on timing); the long profile holds
# every example to the bound of 10 s
settings.register_profile("ci", max_examples=12, deadline=None, derandomize=True, **_common)
settings.register_profile("long", max_examples=1500, deadline=10_000, **_common)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def pool_dir(tmp_path_factory) -> Path:
    """A folder with the pool mission (``m.yaml``) and its world (``pool.obj``)."""
    d = tmp_path_factory.mktemp("pool")
    shutil.copy(REPO / "bathymetry" / "pool.obj", d / "pool.obj")
    data = yaml.safe_load((REPO / "missions" / "pool.yaml").read_text())
    data["world"]["source"] = "pool.obj"
    (d / "m.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    return d


@pytest.fixture(scope="session")
def pool_mission(pool_dir) -> dict:
    """The pool mission as plain data (copy it before changing it)."""
    return yaml.safe_load((pool_dir / "m.yaml").read_text())


@pytest.fixture(scope="session")
def real_log(tmp_path_factory, pool_dir) -> Path:
    """A real 40 s pool run logged in small (16 KiB) chunks, so that damage hits one chunk
    of many."""
    from auvcover.mission.schema import load_mission
    from auvcover.online import run

    path = tmp_path_factory.mktemp("log") / "pool.mcap"
    m = load_mission(pool_dir / "m.yaml")
    run(m, Recorder(path, RecorderOptions(chunk_size=16 * 1024)), duration_s=40.0)
    return path
