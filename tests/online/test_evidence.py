"""The evidence gatherer's trust in the prior: judged across the prior's face, so navigation
drift over a steep flank keeps a right prior, and a prior off the rock is still dropped; the
prior's registration to the bottom-looking beams learns a drift and moves the prior by it."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from auvcover.control.safety import SafetyConfig
from auvcover.online.evidence import EvidenceGatherer
from auvcover.raycast import MeshRayCaster

#: the DVL's four Janus beams, 30° off the vertical (NED: +z down)
_BEAMS = np.array(
    [
        [math.sin(math.radians(30)) * math.cos(a), math.sin(math.radians(30)) * math.sin(a), 0]
        for a in np.radians([45, 135, 225, 315])
    ]
)
_BEAMS[:, 2] = math.cos(math.radians(30))


def _flank(slope_deg: float, shift_n_m: float = 0.0) -> trimesh.Trimesh:
    """A plane flank rising toward -north (depth grows by tan(slope) per metre north), one
    large quad, shifted ``shift_n_m`` north."""
    t = math.tan(math.radians(slope_deg))
    corners = [(-30.0, -30.0), (30.0, -30.0), (30.0, 30.0), (-30.0, 30.0)]
    v = np.array([[n + shift_n_m, e, 10.0 + t * n] for n, e in corners])
    return trimesh.Trimesh(v, [[0, 1, 2], [0, 2, 3]], process=False)


def _misfit(prior: trimesh.Trimesh, truth: trimesh.Trimesh, pings: int = 60) -> float:
    """Fly ``pings`` DVL pings at a point 2.5 m above the flank (navigation exact: the
    difference between prior and truth stands for either a drift or a prior's error), the
    prior not registered: the misfit as measured against the prior as it is."""
    g = EvidenceGatherer(
        SafetyConfig(prior_register=False),
        (1.5, 1.0, 1.0),
        sonar_half_beam_rad=math.radians(10),
        prior_mesh=prior,
    )
    world = MeshRayCaster(truth.vertices, truth.faces)
    eta = np.array([0.0, 0.0, 7.5, 0.0])
    for k in range(pings):
        r = world.cast(np.tile(eta[:3], (4, 1)), _BEAMS, 50.0)
        hit = np.isfinite(r)  # on a flank steeper than a beam, the downhill beams miss
        g.observe_altimeter(0.2 * k, _BEAMS[hit] * r[hit, None], eta, np.zeros(3))
    return g.prior_misfit_m


@pytest.mark.parametrize("slope_deg", [0.0, 45.0, 70.0])
def test_a_navigation_drift_over_a_steep_flank_keeps_a_right_prior(slope_deg):
    # 0.4 m of drift north: 0.4 m · sin(slope) across the face (0.38 m on the 70° flank);
    # along the beams the same drift reads 0.6 m there (next test), above the threshold
    drift = 0.4
    m = _misfit(_flank(slope_deg), _flank(slope_deg, shift_n_m=drift))
    across = drift * math.sin(math.radians(slope_deg))
    assert m == pytest.approx(across, abs=0.02)
    assert m <= SafetyConfig().prior_max_misfit_m


def test_along_the_beams_the_same_drift_would_have_dropped_the_prior():
    # the quantity the old rule measured: the beams' range differences on the 70° flank
    prior, truth = _flank(70.0), _flank(70.0, shift_n_m=0.4)
    eta = np.array([0.0, 0.0, 7.5])
    o = np.tile(eta, (4, 1))
    with np.errstate(invalid="ignore"):  # inf - inf where a beam misses both
        dr = np.abs(
            MeshRayCaster(prior.vertices, prior.faces).cast(o, _BEAMS, 50.0)
            - MeshRayCaster(truth.vertices, truth.faces).cast(o, _BEAMS, 50.0)
        )
    # the two uphill beams hit (the downhill ones miss a flank steeper than they are)
    assert np.isfinite(dr).sum() == 2
    assert np.nanmedian(dr) == pytest.approx(0.4 * math.sin(math.radians(70)) / 0.627, abs=0.01)
    assert np.nanmedian(dr) > SafetyConfig().prior_max_misfit_m


@pytest.mark.parametrize("slope_deg", [0.0, 45.0])
def test_a_prior_off_the_rock_is_dropped(slope_deg):
    # the prior 1.5 m deeper than the seabed measured: across the face it is 1.5 · cos(slope)
    t = math.tan(math.radians(slope_deg))
    truth = _flank(slope_deg)
    prior = _flank(slope_deg, shift_n_m=-1.5 / t if t else 0.0)
    if not t:
        prior = trimesh.Trimesh(truth.vertices + [0.0, 0.0, 1.5], truth.faces, process=False)
    m = _misfit(prior, truth)
    assert m == pytest.approx(1.5 * math.cos(math.radians(slope_deg)), abs=0.05)
    assert m > SafetyConfig().prior_max_misfit_m


def _dome(shift=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    """A seamount: a sphere of radius 10 m, its top at 10 m depth, moved by ``shift``."""
    m = trimesh.creation.icosphere(subdivisions=4, radius=10.0)
    m.apply_translation(np.array([0.0, 0.0, 20.0]) + np.asarray(shift))
    return m


def _fly_over(g: EvidenceGatherer, truth: trimesh.Trimesh, pings: int = 120) -> None:
    """Ping the truth from a circle of radius 6 m at 7 m depth round the dome's top (the
    beams meet its shoulder at varied normals); the navigation is exact, so the prior's
    difference from the truth stands for a drift."""
    world = MeshRayCaster(truth.vertices, truth.faces)
    for k in range(pings):
        a = 2.0 * math.pi * k / 40.0
        eta = np.array([6.0 * math.cos(a), 6.0 * math.sin(a), 7.0, 0.0])  # beams: NED axes
        r = world.cast(np.tile(eta[:3], (4, 1)), _BEAMS, 50.0)
        hit = np.isfinite(r)
        g.observe_altimeter(0.2 * k, _BEAMS[hit] * r[hit, None], eta, np.zeros(3))


def test_the_prior_is_registered_to_a_drift_and_its_points_moved_by_it():
    """The navigation drifted 0.4 m south and 0.3 m east against the seabed (the truth lies
    there from the prior's point of view): the registration learns the shift to 0.03 m,
    the misfit falls to the beams' residue, and the prior's points the safety filter keeps
    clear of lie on the true surface."""
    drift = np.array([-0.4, 0.3, 0.0])
    truth, prior = _dome(drift), _dome()
    g = EvidenceGatherer(
        SafetyConfig(), (1.5, 1.0, 1.0), sonar_half_beam_rad=math.radians(10), prior_mesh=prior
    )
    _fly_over(g, truth)
    assert np.abs(g.prior_shift - drift).max() < 0.03
    assert g.prior_misfit_m < 0.03 and g.prior_trusted
    ev = g.gather(30.0, np.array([6.0, 0.0, 7.0, 0.0]), None)
    pts = ev.points[ev.source == 2]
    assert len(pts) >= 2
    to_truth = np.abs(np.linalg.norm(pts - (np.array([0.0, 0.0, 20.0]) + drift), axis=1) - 10.0)
    assert to_truth.max() < 0.1  # the icosphere's facets are within 0.05 m of the sphere
    # without the registration the same flight leaves the prior where it was
    g0 = EvidenceGatherer(
        SafetyConfig(prior_register=False),
        (1.5, 1.0, 1.0),
        sonar_half_beam_rad=math.radians(10),
        prior_mesh=prior,
    )
    _fly_over(g0, truth)
    assert not g0.prior_shift.any() and g0.prior_misfit_m > 0.2


def test_a_flat_seabed_registers_the_depth_only():
    """Over a flat seabed 1.5 m shallower than the prior only the vertical is observable:
    the shift's depth is learnt, its horizontal stays 0, and the shifted prior is trusted."""
    flat = _flank(0.0)
    prior = trimesh.Trimesh(flat.vertices + [0.0, 0.0, 1.5], flat.faces, process=False)
    g = EvidenceGatherer(
        SafetyConfig(), (1.5, 1.0, 1.0), sonar_half_beam_rad=math.radians(10), prior_mesh=prior
    )
    _fly_over(g, flat, pings=60)
    assert g.prior_shift[2] == pytest.approx(-1.5, abs=0.02)
    assert np.abs(g.prior_shift[:2]).max() < 1e-6
    assert g.prior_trusted


def _heightfield(depth) -> trimesh.Trimesh:
    """A bathymetry surface (one depth per north, east), 0.5 m cells over ±30 m."""
    g = np.arange(-30.0, 30.01, 0.5)
    n, e = np.meshgrid(g, g, indexing="ij")
    v = np.column_stack([n.ravel(), e.ravel(), depth(n, e).ravel()])
    k = len(g)
    i = np.arange(k - 1)[:, None] * k + np.arange(k - 1)[None, :]
    i = i.ravel()
    faces = np.vstack(
        [np.column_stack([i, i + k, i + 1]), np.column_stack([i + 1, i + k, i + k + 1])]
    )
    return trimesh.Trimesh(v, faces, process=False)


def test_what_no_shift_explains_drops_the_prior():
    """A prior with a 2 m high block under the quadrant north and east of the origin, which
    the seabed does not have: flying a circle round the block's corner, the returns over
    the quadrant are 2 m off the prior and the others on it. The registration moves the
    block's corner 1.2 m north and east (within the prior's 1 m per axis), which no further
    shift reconciles: the prior is dropped for 29 % of the flight, over the block, and
    trusted where it is right. The same flight over a right prior trusts it throughout."""

    def seabed(n, e):
        return np.full_like(n, 10.0)

    def block(n, e):
        return np.where((n > 0.25) & (e > 0.25), 8.0, 10.0)

    for prior_depth, trusted_share in ((block, (0.6, 0.8)), (seabed, (1.0, 1.0))):
        g = EvidenceGatherer(
            SafetyConfig(),
            (1.5, 1.0, 1.0),
            sonar_half_beam_rad=math.radians(10),
            prior_mesh=_heightfield(prior_depth),
        )
        world = MeshRayCaster(*(lambda m: (m.vertices, m.faces))(_heightfield(seabed)))
        trusted, misfit = [], []
        for k in range(160):
            a = 2.0 * math.pi * k / 40.0
            eta = np.array([6.0 * math.cos(a), 6.0 * math.sin(a), 7.0, 0.0])
            r = world.cast(np.tile(eta[:3], (4, 1)), _BEAMS, 50.0)
            g.observe_altimeter(0.2 * k, _BEAMS * r[:, None], eta, np.zeros(3))
            trusted.append(g.prior_trusted)
            misfit.append(g.prior_misfit_m)
        share = float(np.mean(trusted))
        assert trusted_share[0] <= share <= trusted_share[1]
        if prior_depth is block:
            assert max(misfit) > 1.0  # the block's 2 m, low-passed over 10 pings
            assert np.abs(g.prior_shift[:2]).max() < 1.5  # not shifted off the circle
        else:
            assert max(misfit) < 0.01


def test_the_prior_point_nearest_the_hull_is_exact_between_the_fan_rays(corner_ridge):
    # a knife-edge ridge 0.6 m off the hull's starboard-forward corner, on its diagonal: the
    # 96-ray fan alone puts the nearest prior rock centimetres too far; the exact nearest
    # point closes the gap to the millimetre
    ridge = corner_ridge
    g = EvidenceGatherer(
        SafetyConfig(), (1.5, 1.0, 1.0), sonar_half_beam_rad=math.radians(10), prior_mesh=ridge
    )
    half = np.array([0.75, 0.5, 0.5])

    def nearest(ev_points: np.ndarray) -> float:
        return float(np.linalg.norm(np.maximum(np.abs(ev_points) - half, 0.0), axis=1).min())

    ev = g.gather(0.0, np.zeros(4), None)
    assert np.all(ev.source == 2)
    assert nearest(ev.points) == pytest.approx(0.6, abs=1e-3)
    fan = g._prior_dirs * g._prior.cast(np.zeros((96, 3)), g._prior_dirs, g.reach)[:, None]
    assert nearest(fan[np.isfinite(fan).all(axis=1)]) > 0.6 + 0.02


def test_a_return_short_of_the_prior_beyond_an_edge_does_not_pull_the_shift():
    """At the surface over a hull's edge (session 9's dev wreck launch): the navigation puts
    the prior's hull 0.1 m south of the real one, so one 24 m beam returns off the real
    hull's top just inside its edge while the same beam against the prior passes the edge
    and meets the seabed 1.5 m farther. That return is rock where the prior has water, 0.05
    m from the prior's edge: the shift stays within 0.1 m of the drift at every ping (along
    the beam's seabed it read 1.3 m across), and the prior is trusted throughout."""

    def scene(edge_n: float) -> trimesh.Trimesh:
        seabed = _heightfield(lambda n, e: np.full_like(n, 22.0))
        hull = trimesh.creation.box(extents=(28.5, 40.0, 1.3))
        hull.apply_translation([edge_n - 14.25, 0.0, 22.0 - 0.65])  # top at 20.7 m
        return trimesh.util.concatenate([seabed, hull])

    truth, prior = scene(8.5), scene(8.4)
    world = MeshRayCaster(truth.vertices, truth.faces)
    g = EvidenceGatherer(
        SafetyConfig(), (1.5, 1.0, 1.0), sonar_half_beam_rad=math.radians(10), prior_mesh=prior
    )
    eta = np.zeros(4)
    r = world.cast(np.zeros((4, 3)), _BEAMS, 60.0)
    # the 45° beam meets the real hull's top 0.05 m inside its edge (at n = 8.45 m)
    assert r[0] == pytest.approx(20.7 / math.cos(math.radians(30)), abs=1e-3)
    r_prior = MeshRayCaster(prior.vertices, prior.faces).cast(np.zeros((1, 3)), _BEAMS[:1], 60.0)
    assert r_prior[0] - r[0] == pytest.approx(1.3 / math.cos(math.radians(30)), abs=1e-3)
    shifts = []
    for k in range(30):
        g.observe_altimeter(0.2 * k, _BEAMS * r[:, None], eta, np.zeros(3))
        shifts.append(g.prior_shift.copy())
        assert g.prior_trusted
    shifts = np.array(shifts)
    assert np.abs(shifts - [0.1, 0.0, 0.0]).max() < 0.1
    assert g.prior_misfit_m < 0.06
