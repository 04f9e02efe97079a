"""Fixtures of the sweep tests: an in-process Dask cluster (threads, so that a test can
inject a fault with monkeypatch) and tiny campaigns (c_object transect, 6-15 s simulated)."""

from __future__ import annotations

import pytest

distributed = pytest.importorskip("distributed", reason="the sweep extra is not installed")


@pytest.fixture(scope="module")
def client():
    """One in-process worker thread (the engine is the same code the worker processes run)."""
    with (
        distributed.LocalCluster(
            n_workers=1,
            threads_per_worker=1,
            processes=False,
            dashboard_address=None,
            worker_dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as c,
    ):
        yield c


@pytest.fixture
def tiny(repo, tmp_path):
    """A campaign factory: c_object transect, seeds and --set grid as given."""
    from auvcover.sweep import build_campaign

    def make(
        seeds="0-1", sets=(), out="camp", duration_s=8.0, missions=None, worlds=(), plan_sets=()
    ):
        return build_campaign(
            [str(repo / "missions/c_object.yaml")] if missions is None else missions,
            list(worlds),
            seeds=seeds,
            sets=list(sets),
            plan_sets=list(plan_sets),
            duration_s=duration_s,
            out_dir=tmp_path / out,
        )

    return make
