"""GeoJSON export of a plan in the source CRS (issue 2 §4; paper §5.1, Fig. 11 top view).

Coordinates are ``[easting, northing]`` with the local origin added back, so the file
overlays the source bathymetry in QGIS or ``ogrinfo``. The CRS goes in the (GDAL-honoured)
legacy ``crs`` member as ``urn:ogc:def:crs:EPSG::n`` when an EPSG code is known, and the
source WKT in the foreign member ``crs_wkt``. Features: ``contour`` (the edge), ``path``
(offset path), ``start`` (numbered start point), ``transit``; depths in properties.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from .types import CoveragePlan

__all__ = ["plan_to_geojson", "epsg_code"]


def epsg_code(crs: str | None) -> int | None:
    """EPSG code of ``crs`` (``"EPSG:n"``, or WKT with an EPSG authority / a UTM zone name)."""
    if not crs:
        return None
    m = re.fullmatch(r"\s*EPSG:(\d+)\s*", crs, flags=re.IGNORECASE)
    if m:
        return int(m.group(1))
    m = re.findall(r'AUTHORITY\["EPSG",\s*"?(\d+)"?\]', crs)
    if m:
        # the last authority of a WKT1 PROJCS is the CRS itself
        return int(m[-1])
    m = re.search(r"WGS[_ ]?1984[_ ]UTM[_ ]Zone[_ ](\d{1,2})([NS])", crs, flags=re.IGNORECASE)
    if m:
        zone, hemi = int(m.group(1)), m.group(2).upper()
        return (32600 if hemi == "N" else 32700) + zone
    return None


def _en(ne: np.ndarray, origin: np.ndarray) -> list[list[float]]:
    ne = np.atleast_2d(ne)
    return [[round(float(e + origin[0]), 3), round(float(n + origin[1]), 3)] for n, e in ne]


def plan_to_geojson(plan: CoveragePlan, origin: np.ndarray, crs: str | None) -> dict[str, Any]:
    """A GeoJSON FeatureCollection of ``plan``.

    Parameters
    ----------
    origin : (3,) float, local origin easting, northing, elevation [m].
    crs : source CRS (WKT or ``EPSG:n``) or None.
    """
    origin = np.zeros(3) if origin is None else np.asarray(origin, dtype=float)
    feats: list[dict[str, Any]] = []

    def add(kind: str, gtype: str, coords: Any, **props: Any) -> None:
        feats.append(
            {
                "type": "Feature",
                "geometry": {"type": gtype, "coordinates": coords},
                "properties": {"kind": kind, **props},
            }
        )

    for i, lp in enumerate(plan.loops):
        common = {"loop": i + 1, "level": lp.level_index + 1, "depth_m": round(lp.depth_m, 3)}
        add(
            "contour",
            "LineString",
            _en(lp.contour, origin),
            closed=bool(lp.contour_closed),
            **common,
        )
        add(
            "path",
            "LineString",
            _en(lp.path, origin),
            closed=bool(lp.closed),
            length_m=round(lp.length_m, 2),
            n_edges=int(lp.n_edges),
            **common,
        )
        add(
            "start",
            "Point",
            _en(lp.start, origin)[0],
            heading_deg=round(float(np.degrees(lp.start_heading_rad)) % 360.0, 2),
            **common,
        )
    for i, t in enumerate(plan.transits):
        add(
            "transit",
            "LineString",
            _en(t.waypoints[:, :2], origin),
            transit=i + 1,
            to_loop=i + 1,
            resolution=t.resolution,
            length_m=round(t.length_m, 2),
            depths_m=[round(float(d), 3) for d in t.waypoints[:, 2]],
        )
    doc: dict[str, Any] = {"type": "FeatureCollection", "name": "auvcover_plan", "features": feats}
    code = epsg_code(crs)
    if code is not None:
        doc["crs"] = {"type": "name", "properties": {"name": f"urn:ogc:def:crs:EPSG::{code}"}}
    if crs:
        doc["crs_wkt"] = crs
    return doc
