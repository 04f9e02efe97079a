"""Coverage against closed forms.

Analytic case (issue 5): a vertical cylinder of radius r, its axis the depth axis, is followed
at distance Ω at depth z0 by a circular trajectory of radius R = r + Ω, the camera looking at
the axis. A surface point at azimuth offset φ from the camera and height h above or below z0
is, from the camera at (R, 0, z0), at v = (r cos φ − R, r sin φ, h). It is inside the circular
cone of half-angle α/2 about the axis (−1, 0, 0) when

    r² sin²φ + h² ≤ tan²(α/2) · (R − r cos φ)².

With c = cos φ the right side minus r²(1 − c²) is a convex quadratic in c, so over the visible
arc its maximum is at an end: at c = 1 (the facing point) it is tan²(α/2)·Ω²; at the tangent
point c = r/R it is (R² − r²)/R² · (tan²(α/2)(R² − r²) − r²), negative for r = 10, Ω = 5,
α = 60°. So the point is imaged by some pose of the (dense) circle iff |h| ≤ Ω·tan(α/2): a band
of height 2·Ω·tan(α/2) all around — the paper's footprint (§5.1). The view distance there is
Ω / cos(α/2) = 1.15 Ω, inside the useful range 2Ω, and the incidence is at most α/2 = 30°,
inside the incidence limit. The covered fraction of a side of height H is 2·Ω·tan(α/2) / H.

If the useful range ρ is below Ω / cos(α/2), the range binds instead: |h| ≤ sqrt(ρ² − Ω²)
(the view distance grows with φ, so φ = 0 is again the best pose).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from auvcover.report import report
from auvcover.report.config import CameraConfig, CoverageConfig
from auvcover.report.coverage import (
    Camera,
    camera_coverage,
    following_cameras,
    sample_poses,
    target_faces,
)
from auvcover.report.synthetic import cylinder_mesh

R_CYL, OMEGA, Z0 = 10.0, 5.0, 20.0
TOP, BOTTOM = 12.0, 28.0


@pytest.fixture(scope="module")
def cylinder():
    return cylinder_mesh(R_CYL, TOP, BOTTOM, 256, 128)


def _circle_cameras(mount=0.0):
    big_r = R_CYL + OMEGA
    th = np.arange(0.0, 2.0 * np.pi, 1.0 / big_r)  # one pose per metre of track
    pose = np.column_stack(
        [big_r * np.cos(th), big_r * np.sin(th), np.full_like(th, Z0), th + np.pi]
    )
    return following_cameras(pose, mount)


def _camera(aperture_deg=60.0, range_m=None):
    cfg = CameraConfig(aperture_deg=aperture_deg, range_m=range_m)
    return Camera.from_config(cfg, plan_aperture_rad=None, offset_m=OMEGA)


def _side_faces(mesh):
    return target_faces(mesh, (0.0, 100.0), None, np.radians(20.0))


@pytest.mark.parametrize("aperture_deg", [60.0, 40.0])
def test_cylinder_band_matches_closed_form(cylinder, aperture_deg):
    pos, axes = _circle_cameras()
    res = camera_coverage(
        cylinder, _side_faces(cylinder), pos, axes, _camera(aperture_deg), CoverageConfig()
    )
    expected = 2.0 * OMEGA * math.tan(math.radians(aperture_deg) / 2.0) / (BOTTOM - TOP)
    assert res.summary["fraction"] == pytest.approx(expected, rel=0.02)
    # the side area is 2πrH up to the polygonal approximation
    assert res.summary["target_area_m2"] == pytest.approx(
        2 * math.pi * R_CYL * (BOTTOM - TOP), rel=0.01
    )
    # best incidence never exceeds α/2 (reached at the band edges)
    assert res.summary["incidence_deg"]["max"] <= aperture_deg / 2.0 + 1.5
    assert res.summary["incidence_deg"]["max"] >= aperture_deg / 2.0 - 3.0
    # imaged faces are exactly those within the band (up to one face row)
    dz = np.abs(res.centroid[:, 2] - Z0)
    half = OMEGA * math.tan(math.radians(aperture_deg) / 2.0)
    assert res.imaged[dz < half - 0.3].all()
    assert not res.imaged[dz > half + 0.3].any()


def test_cylinder_band_limited_by_range(cylinder):
    rho = 5.5  # < Ω / cos 30° = 5.77 m: the range binds
    pos, axes = _circle_cameras()
    res = camera_coverage(
        cylinder, _side_faces(cylinder), pos, axes, _camera(60.0, rho), CoverageConfig()
    )
    expected = 2.0 * math.sqrt(rho**2 - OMEGA**2) / (BOTTOM - TOP)
    assert res.summary["fraction"] == pytest.approx(expected, rel=0.02)


def test_camera_facing_away_images_nothing(cylinder):
    pos, axes = _circle_cameras()
    res = camera_coverage(cylinder, _side_faces(cylinder), pos, -axes, _camera(), CoverageConfig())
    assert res.summary["fraction"] == 0.0


def test_occluder_shadow_not_imaged():
    # wall: north face of a box at n ∈ [-1, 0]; occluder box n ∈ [2, 3], e ∈ [-1, 1];
    # camera at n = 5 looking south. Shadow on the wall: |e| < 1 · 5 / (5 − 3) = 2.5 (near
    # edge n = 3 of the occluder casts the widest shadow) at mid-height.
    wall = trimesh.creation.box(extents=[1.0, 20.0, 20.0])
    wall.apply_translation([-0.5, 0.0, 10.0])
    wall = wall.subdivide_to_size(0.4, max_iter=20)
    occ = trimesh.creation.box(extents=[1.0, 2.0, 30.0])
    occ.apply_translation([2.5, 0.0, 10.0])
    mesh = trimesh.util.concatenate([wall, occ])
    c = mesh.triangles_center
    north_face = np.flatnonzero((np.abs(c[:, 0]) < 1e-6) & (mesh.face_normals[:, 0] > 0.9))
    cam = Camera.from_config(
        CameraConfig(aperture_deg=90.0, range_m=20.0), plan_aperture_rad=None, offset_m=5.0
    )
    res = camera_coverage(
        mesh,
        north_face,
        np.array([[5.0, 0.0, 10.0]]),
        np.array([[-1.0, 0.0, 0.0]]),
        cam,
        CoverageConfig(),
    )
    e = res.centroid[:, 1]
    dz = np.abs(res.centroid[:, 2] - 10.0)
    in_cone = np.hypot(e, dz) < 5.0 * math.tan(math.radians(45.0)) - 0.3
    shadow = np.abs(e) < 2.5 - 0.3
    assert (~res.imaged[shadow]).all()
    lit = in_cone & (np.abs(e) > 2.5 + 0.3)
    assert lit.sum() > 20 and res.imaged[lit].all()


def test_target_faces_band_and_slope(cylinder):
    faces = target_faces(cylinder, (18.0, 22.0), None, np.radians(20.0))
    c = cylinder.triangles_center[faces]
    assert (c[:, 2] >= 18.0).all() and (c[:, 2] <= 22.0).all()
    assert (np.abs(cylinder.face_normals[faces, 2]) < 0.2).all()  # no cap faces
    box = np.array([[0.0, -20.0], [20.0, 20.0]])  # northern half only
    north = target_faces(cylinder, (18.0, 22.0), box, np.radians(20.0))
    assert len(north) == pytest.approx(len(faces) / 2, rel=0.05)


def test_sample_poses_by_track_and_turn():
    line = np.column_stack(
        [np.arange(0.0, 10.05, 0.1), np.zeros(101), np.full(101, 5.0), np.zeros(101)]
    )
    assert len(sample_poses(line, 1.0, 5.0, 0.5)) == 11
    turn = np.column_stack(
        [np.zeros(91), np.zeros(91), np.full(91, 5.0), np.radians(np.arange(91.0))]
    )
    # a 90° turn in place at Ω = 5 m sweeps 5·π/2 = 7.85 m of view
    assert len(sample_poses(turn, 1.0, 5.0, 0.5)) == 8
    assert len(sample_poses(line * [1, 1, 0, 1], 1.0, 5.0, 0.5)) == 0  # at the surface


def test_report_coverage_and_overhead(circle, small_cylinder):
    doc = report(circle, world_mesh=small_cylinder).doc
    cov = doc["coverage"]
    half = OMEGA * math.tan(math.radians(30.0))
    assert cov["band_m"] == pytest.approx([Z0 - half, Z0 + half])
    # the target band is the planned footprint, which the loop images entirely
    assert doc["coverage_fraction"] == pytest.approx(1.0, abs=0.02)
    over = doc["overhead_survey"]
    # the best survey for a 10 m camera would fly at 22.9 − 10·cos 30° = 14.2 m, inside the
    # cylinder: it keeps coverage.overhead_clearance_m (2 m) above the summit at 10 m instead
    assert over["summit_depth_m"] == pytest.approx(10.0) and over["depth_m"] == pytest.approx(8.0)
    top = Z0 - half
    assert over["line_spacing_m"] == pytest.approx(2.0 * (top - 8.0) * math.tan(math.radians(30.0)))
    assert over["altitude_above_band_top_m"] == pytest.approx(top - 8.0)
    # vertical walls seen from above: grazing (90°) incidence, nothing imaged
    assert over["fraction"] == 0.0
    hist = cov["incidence_deg"]["histogram"]
    assert sum(hist["area_fraction"]) == pytest.approx(cov["fraction"])


def test_overhead_survey_over_an_island(circle):
    """A structure that breaks the surface: the survey flies at its minimum depth, says so."""
    island = cylinder_mesh(10.0, -2.0, 30.0, 128, 40)  # r = 10 m, 2 m above the surface
    doc = report(circle, world_mesh=island).doc
    over = doc["overhead_survey"]
    assert over["summit_depth_m"] == pytest.approx(-2.0)
    assert over["depth_m"] == pytest.approx(1.0)  # coverage.overhead_min_depth_m
    # lines spaced by the footprint on the target band's top (17.1 m), not on the summit
    top = Z0 - OMEGA * math.tan(math.radians(30.0))
    assert over["line_spacing_m"] == pytest.approx(2.0 * (top - 1.0) * math.tan(math.radians(30.0)))
    assert over["note"].startswith("the structure rises to 2.0 m above the surface")
    assert "16.1 m above the target band, beyond the camera's 10 m range" in over["note"]
    assert (
        "note"
        not in report(circle, world_mesh=cylinder_mesh(10.0, 10.0, 30.0, 128, 40)).doc[
            "overhead_survey"
        ]
    )
    # the terminal and the HTML page print it under the headline table
    from auvcover.report.html import render_html, report_notes

    assert report_notes(doc) == [f"overhead survey: {over['note']}"]
    page = render_html(doc, {}, {})
    assert '<p class="note">overhead survey: the structure rises to 2.0 m' in page


def test_slope_classes_of_a_cylinder(circle, small_cylinder):
    """A vertical cylinder is all > 80°: the class table holds the whole target, the others
    are empty (no area, no fraction)."""
    doc = report(circle, world_mesh=small_cylinder).doc
    for key in ("coverage", "overhead_survey"):
        rows = {r["class"]: r for r in doc[key]["by_slope"]}
        assert list(rows) == ["0–30°", "30–60°", "60–80°", "> 80° and overhangs"]
        steep = rows["> 80° and overhangs"]
        assert steep["target_area_m2"] == pytest.approx(doc[key]["target_area_m2"])
        assert steep["fraction"] == pytest.approx(doc[key]["fraction"])
        assert rows["0–30°"]["target_area_m2"] == 0.0 and rows["0–30°"]["fraction"] is None


def test_targets_within_reach_outside_the_paths_box():
    """Inside a tank (the inner wall of a tube of radius 20 m) a loop at r = 15 m: the wall
    lies outside the loop's north/east box, within Ω + range of it."""
    from auvcover.report.coverage import reach_region

    tube = cylinder_mesh(20.0, 10.0, 30.0, 128, 40)
    a = np.linspace(0.0, 2.0 * np.pi, 200)
    path = np.column_stack([15.0 * np.cos(a), 15.0 * np.sin(a)])
    box = np.array([path.min(axis=0), path.max(axis=0)])
    band = (18.0, 22.0)
    in_band = target_faces(tube, band, None, np.radians(20.0))
    in_box = target_faces(tube, band, box, np.radians(20.0))
    reach = target_faces(tube, band, None, np.radians(20.0), reach_region([path], 15.0))
    assert len(in_box) < 0.6 * len(in_band)  # the box keeps only the wall's diagonals
    assert set(reach) == set(in_band)
    near = target_faces(tube, band, None, np.radians(20.0), reach_region([path], 4.0))
    assert len(near) == 0  # the wall is 5 m from the loop


def test_no_target_surface_says_why(circle):
    """A world with nothing in the planned band: no coverage figure, and the reason."""
    deep = cylinder_mesh(10.0, 30.0, 40.0, 64, 20)  # 30–40 m, the band is 17.1–22.9 m
    doc = report(circle, world_mesh=deep).doc
    assert doc["coverage"]["reason"].startswith(
        "the true world has no face in the band 17.1–22.9 m"
    )
    assert doc["coverage_fraction"] is None
    assert doc["missing_figures"]["coverage_map"] == doc["coverage"]["reason"]
