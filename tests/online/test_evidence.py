"""The evidence gatherer's trust in the prior: judged across the prior's face, so navigation
drift over a steep flank keeps a right prior, and a prior off the rock is still dropped."""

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
    difference between prior and truth stands for either a drift or a prior's error)."""
    g = EvidenceGatherer(
        SafetyConfig(), (1.5, 1.0, 1.0), sonar_half_beam_rad=math.radians(10), prior_mesh=prior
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
