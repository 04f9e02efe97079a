"""The default launch point of a mesh prior: over the deepest seabed seen from the surface,
with open water around it (not over the deepest triangle, which may be a pile's foot)."""

from __future__ import annotations

import numpy as np
import trimesh

from auvcover.bathymetry.core import Bathymetry
from auvcover.planning.core import LAUNCH_CLEAR_M, default_launch


def _seabed_with_a_pile(pile_foot_m: float) -> Bathymetry:
    """A 40 m square seabed sloping from 10 m (north edge) to 14 m (south edge), and a
    pile of radius 0.5 m at (-15, 0), standing 1 m out of the water with its foot buried
    ``pile_foot_m`` deep, next to the deepest seabed."""
    v = np.array(
        [[-20.0, -20.0, 14.0], [-20.0, 20.0, 14.0], [20.0, 20.0, 10.0], [20.0, -20.0, 10.0]]
    )
    seabed = trimesh.Trimesh(v, [[0, 2, 1], [0, 3, 2]], process=False)
    pile = trimesh.creation.cylinder(radius=0.5, height=pile_foot_m + 1.0)
    pile.apply_translation([-15.0, 0.0, 0.5 * (pile_foot_m + 1.0) - 1.0])
    mesh = trimesh.util.concatenate([seabed, pile])
    return Bathymetry(source="test", origin=np.zeros(3), mesh=mesh)


def test_the_launch_is_over_open_water_not_over_a_buried_pile_foot():
    b = _seabed_with_a_pile(pile_foot_m=18.0)
    # the deepest triangle is the pile's foot at 18 m, the old launch point
    tri = b.mesh.triangles
    foot = tri[int(np.argmax(tri[:, :, 2].mean(axis=1))), :, :2].mean(axis=0)
    assert np.hypot(*(foot - [-15.0, 0.0])) < 0.5
    launch = default_launch(b)
    # the deepest seabed (the south edge), and clear of the pile by the hull's room
    assert launch[0] < -20.0 + LAUNCH_CLEAR_M + 0.6
    assert np.hypot(*(launch - [-15.0, 0.0])) > 0.5 + LAUNCH_CLEAR_M
