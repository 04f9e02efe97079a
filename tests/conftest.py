"""Shared fixtures. Tests needing ../shared/data skip with a reason when it is missing,
and fail instead when AUVCOVER_REQUIRE_SHARED=1 (set by .ci/run)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO.parent / "shared" / "data"


def _shared(rel: str) -> Path:
    path = SHARED_DATA / rel
    if not path.exists():
        msg = f"{path} is missing (the shared data folder beside the repo)"
        if os.environ.get("AUVCOVER_REQUIRE_SHARED") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    return path


@pytest.fixture
def cirs_tank_obj() -> Path:
    """The CIRS pool mesh (OBJ, NED, z positive down)."""
    return _shared("cirs_tank/cirs_tank.obj")


@pytest.fixture
def medes_asc() -> Path:
    """The Medes Islands ESRI ASCII grid (UTM 31N, z elevation, land = NODATA)."""
    return _shared("medes_islands/medes_bathy_10m_utm31n.asc")


@pytest.fixture
def repo() -> Path:
    return REPO
