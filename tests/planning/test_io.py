"""mission.yaml round trip and GeoJSON export of a plan."""

from __future__ import annotations

import json

import numpy as np
import pytest

from auvcover.bathymetry.core import Bathymetry
from auvcover.errors import PlanningError
from auvcover.mission.build import build_mission
from auvcover.mission.schema import dump_mission, load_mission
from auvcover.planfile import plan_summary
from auvcover.planning import PlanParams, plan
from auvcover.planning.geojson import GeojsonCrs, epsg_code, plan_to_geojson

from .helpers import cone


def _plan():
    b = cone()
    b = Bathymetry(
        source="cone",
        origin=np.array([515000.0, 4652000.0, 0.0]),
        crs="EPSG:32631",
        north=b.north,
        east=b.east,
        depth=b.depth,
    )
    return b, plan(b, PlanParams(levels_m=(33.0, 31.0), launch_ne_m=(-50.0, -50.0)))


def test_yaml_round_trip_gives_the_same_plan(tmp_path):
    b, p = _plan()
    m = build_mission(b, p, source="cone.xyz", name="cone")
    f = tmp_path / "m.yaml"
    f.write_text(dump_mission(m))
    back = load_mission(f)
    q = back.plan
    assert back.control.horizontal.offset_m == 5.0
    assert back.origin.tolist() == [515000.0, 4652000.0, 0.0] and back.crs == "EPSG:32631"
    assert q.levels_m == p.levels_m and q.delta_lambda_m == pytest.approx(
        p.delta_lambda_m, abs=1e-3
    )
    assert q.params == p.params
    assert len(q.loops) == len(p.loops) and len(q.transits) == len(p.transits)
    for a, c in zip(p.loops, q.loops, strict=True):
        assert c.depth_m == a.depth_m and c.closed == a.closed and c.n_edges == a.n_edges
        assert np.abs(c.path - a.path).max() <= 5e-4
        assert np.abs(c.start - a.start).max() <= 5e-4
        assert c.start_heading_rad == pytest.approx(a.start_heading_rad, abs=1e-3)
        assert c.length_m == pytest.approx(a.length_m, abs=0.01)
    for a, c in zip(p.transits, q.transits, strict=True):
        assert c.resolution == a.resolution
        assert c.length_m == pytest.approx(a.length_m, abs=1e-2)
    assert q.edge_counts == p.edge_counts


def test_geojson_rfc7946_wgs84_by_default():
    from pyproj import Transformer

    b, p = _plan()
    doc = json.loads(json.dumps(plan_to_geojson(p, b.origin, b.crs)))
    assert "crs" not in doc  # RFC 7946 dropped it
    assert doc["source_epsg"] == 32631 and doc["source_crs"] == b.crs
    assert doc["local_origin"] == {
        "easting_m": 515000.0,
        "northing_m": 4652000.0,
        "elevation_m": 0.0,
    }
    start = next(f for f in doc["features"] if f["properties"]["kind"] == "start")
    lon, lat = start["geometry"]["coordinates"]
    e = p.loops[0].start[1] + 515000.0
    n = p.loops[0].start[0] + 4652000.0
    ref_lon, ref_lat = Transformer.from_crs("EPSG:32631", "EPSG:4326", always_xy=True).transform(
        e, n
    )
    assert lon == pytest.approx(ref_lon, abs=2e-8) and lat == pytest.approx(ref_lat, abs=2e-8)
    assert 3.0 < lon < 3.3 and 42.0 < lat < 42.1  # the Medes area, lon first
    path = next(f for f in doc["features"] if f["properties"]["kind"] == "path")
    ring = path["geometry"]["coordinates"]
    assert ring[0] == ring[-1]


def test_geojson_wgs84_needs_a_crs():
    b, p = _plan()
    with pytest.raises(PlanningError, match="no CRS") as err:
        plan_to_geojson(p, b.origin, None)
    assert "--geojson-crs source" in str(err.value)
    local = plan_to_geojson(p, b.origin, None, GeojsonCrs.source)
    assert "crs" not in local and len(local["features"]) == len(
        plan_to_geojson(p, b.origin, b.crs)["features"]
    )


def test_geojson_in_source_crs():
    b, p = _plan()
    doc = json.loads(json.dumps(plan_to_geojson(p, b.origin, b.crs, GeojsonCrs.source)))
    assert doc["crs"]["properties"]["name"] == "urn:ogc:def:crs:EPSG::32631"
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    assert kinds.count("path") == 2 and kinds.count("start") == 2 and kinds.count("transit") == 2
    start = next(f for f in doc["features"] if f["properties"]["kind"] == "start")
    e, n = start["geometry"]["coordinates"]
    # [easting, northing] with the origin added back
    assert e == pytest.approx(p.loops[0].start[1] + 515000.0, abs=1e-3)
    assert n == pytest.approx(p.loops[0].start[0] + 4652000.0, abs=1e-3)
    path = next(f for f in doc["features"] if f["properties"]["kind"] == "path")
    ring = path["geometry"]["coordinates"]
    assert ring[0] == ring[-1] and path["properties"]["depth_m"] == 33.0


def test_epsg_from_wkt():
    wkt = 'PROJCS["WGS_1984_UTM_Zone_31N",GEOGCS["GCS_WGS_1984",DATUM["D_WGS_1984"]]]'
    assert epsg_code(wkt) == 32631
    assert epsg_code("EPSG:25831") == 25831
    assert epsg_code(None) is None and epsg_code('LOCAL_CS["x"]') is None


def test_summary_doc():
    _, p = _plan()
    doc = plan_summary(p, "m.yaml")
    assert doc["levels_m"] == [33.0, 31.0] and doc["mission"] == "m.yaml"
    assert doc["loops"][0]["start_n_m"] == pytest.approx(p.loops[0].start[0], abs=1e-3)
    assert doc["total_path_m"] == pytest.approx(p.total_path_m, abs=1e-3)
