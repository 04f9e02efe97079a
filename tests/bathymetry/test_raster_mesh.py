"""ESRI ASCII grid, GeoTIFF and mesh readers (issue 2 §2, §6)."""

from __future__ import annotations

import numpy as np
import pytest

from auvcover.bathymetry import load
from auvcover.errors import BathymetryError

ASC = """ncols 4
nrows 3
{ll}corner 1000.0
yllcorner 2000.0
cellsize 2.0
NODATA_value -9999
-1 -2 -9999 -4
-5 -6 -7 -8
-9999 -10 -11 -12
"""


def test_asc_nodata_rows_north_first_and_corner(tmp_path):
    path = tmp_path / "g.asc"
    path.write_text(ASC.format(ll="xll"))
    b = load(path)
    assert b.depth.shape == (3, 4)
    assert int(np.isnan(b.depth).sum()) == 2
    # row 0 of the file is the north row: it becomes the last (largest northing) row
    np.testing.assert_array_equal(b.depth[2], [1.0, 2.0, np.nan, 4.0])
    np.testing.assert_array_equal(b.depth[0, 1:], [10.0, 11.0, 12.0])
    # corner + half a cell = first node centre; small coordinates keep a zero origin
    np.testing.assert_array_equal(b.east, [1001.0, 1003.0, 1005.0, 1007.0])
    np.testing.assert_array_equal(b.north, [2001.0, 2003.0, 2005.0])
    path.write_text(
        ASC.format(ll="xll").replace("xllcorner", "xllcenter").replace("yllcorner", "yllcenter")
    )
    np.testing.assert_array_equal(load(path).east, [1000.0, 1002.0, 1004.0, 1006.0])


def test_asc_bad_value_and_count(tmp_path):
    path = tmp_path / "g.asc"
    path.write_text(ASC.format(ll="xll").replace("-10 ", "x10 "))
    with pytest.raises(BathymetryError, match=r"g\.asc:9: not a number: 'x10'"):
        load(path)
    path.write_text(ASC.format(ll="xll").replace("-11 -12", "-11"))
    with pytest.raises(BathymetryError, match="expected 3×4 = 12 values, found 11"):
        load(path)


def test_medes_grid(medes_asc):
    b = load(medes_asc)
    assert b.depth.shape == (221, 221)
    assert int(np.isnan(b.depth).sum()) > 0  # land
    np.testing.assert_array_equal(b.origin, [517400.0, 4653800.0, 0.0])  # first cell centre
    assert "UTM_Zone_31N" in b.crs
    assert b.east[0] == 0.0 and b.east[-1] == pytest.approx(2200.0)
    lo, hi = b.depth_range_m
    assert 0.0 < lo < 1.0 and 65.0 < hi < 80.0


def test_geotiff_round_trip(tmp_path):
    rasterio = pytest.importorskip("rasterio")
    from rasterio.transform import Affine

    z = -np.arange(12, dtype=np.float32).reshape(3, 4) - 1.0
    z[1, 2] = -9999.0
    path = tmp_path / "g.tif"
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        height=3,
        width=4,
        count=1,
        dtype="float32",
        crs="EPSG:32631",
        transform=Affine(2.0, 0.0, 515000.0, 0.0, -2.0, 4652006.0),
        nodata=-9999.0,
    ) as ds:
        ds.write(z, 1)
    b = load(path)
    assert b.depth.shape == (3, 4)
    assert int(np.isnan(b.depth).sum()) == 1
    np.testing.assert_array_equal(b.origin, [515001.0, 4652001.0, 0.0])
    np.testing.assert_array_equal(b.east, [0.0, 2.0, 4.0, 6.0])
    np.testing.assert_array_equal(b.north, [0.0, 2.0, 4.0])
    np.testing.assert_array_equal(b.depth[::-1][0], [1.0, 2.0, 3.0, 4.0])  # file row 0 = north
    assert "UTM zone 31N" in b.crs


def test_cirs_tank_weld(cirs_tank_obj):
    b = load(cirs_tank_obj, file_frame="ned")
    assert len(b.mesh.vertices) == 114
    assert len(b.mesh.faces) == 200
    assert b.mesh.bounds[1, 2] == pytest.approx(5.0)  # the 5 m flat, depth positive down
    np.testing.assert_array_equal(b.origin, 0.0)


def test_enu_mesh_is_converted_to_ned(tmp_path):
    path = tmp_path / "t.obj"
    # x east, y north, z elevation
    path.write_text("v 0 0 -10\nv 4 0 -12\nv 0 2 -11\nf 1 2 3\n")
    b = load(path)
    np.testing.assert_allclose(b.mesh.vertices[:, 0].max(), 2.0)  # north = file y
    np.testing.assert_allclose(b.mesh.vertices[:, 1].max(), 4.0)  # east = file x
    assert b.depth_range_m == (10.0, 12.0)
    assert b.mesh.face_normals[0, 2] < 0  # up, into the water


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("p.obj", "v 0 0 -1\nv 1 0 -1\nv 0 1 -1\n"),  # a point cloud
        ("d.obj", "v 0 0 -1\nv 1 0 -1\nv 2 0 -1\nf 1 2 3\n"),  # only a degenerate face
        ("l.obj", "v 0 0 -1\nv 1 0 -1\nl 1 2\n"),  # a path
    ],
)
def test_mesh_not_a_surface(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(BathymetryError, match="not a surface"):
        load(path)


def test_garbage_mesh(tmp_path):
    path = tmp_path / "g.stl"
    path.write_bytes(b"\x00\x01garbage" * 3)
    with pytest.raises(BathymetryError, match=r"g\.stl"):
        load(path)
