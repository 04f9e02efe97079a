"""How the on-line stack sets up its local map (issue 16): rolled or not, how far misses clear."""

from __future__ import annotations

import pytest

from auvcover.mission.schema import apply_overrides, load_mission
from auvcover.online import OnlineStack


@pytest.mark.parametrize(
    "name, sets, rolling",
    [
        ("pier", [], False),  # coverage: the map is reset at each loop and approach
        ("pier", ["mapping.roll_in_loops=true"], True),
        ("c_object", [], True),  # a transect is never reset: the tree is rolled
    ],
)
def test_a_coverage_map_is_not_rolled_within_a_loop(repo, name, sets, rolling):
    m = apply_overrides(load_mission(repo / "missions" / f"{name}.yaml"), sets)[0]
    assert OnlineStack(m).local_map.rolling is rolling


def test_misses_clear_to_the_farthest_box_corner_when_asked(repo):
    m = load_mission(repo / "missions" / "seamount.yaml")
    assert OnlineStack(m).local_map.free_range == m.sonar.max_range_m == 20.0
    m = apply_overrides(m, ["mapping.misses_to_reach=true"])[0]
    # the right region's far corner from the sonar (mount x 0.5 m): hull 1.5 x 1 x 1 m,
    # reach 2 x 5 m, margins 1 and 0.5 m, plus one 0.2 m cell
    far = (2.25**2 + 10.5**2 + 1.0**2) ** 0.5 + 0.2
    assert OnlineStack(m).local_map.free_range == pytest.approx(far, abs=1e-9)
