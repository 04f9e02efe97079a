"""The 90° concave-corner turn (METHOD.md §4.1) in a tight pool: which right-region fits
count, and the stopping-distance lead (``turn_lead_s``)."""

from __future__ import annotations

import functools
import math

from auvcover.control.config import HorizontalConfig
from auvcover.control.horizontal import FOLLOW, RECOVERY, TURN90, HorizontalFollower
from auvcover.testing import estimate

# estimates at the pool's δh 1.5 m
Est = functools.partial(estimate, d=1.5)


NONE = Est(detected=False, d=float("nan"), a=float("nan"))


def test_steep_right_fit_is_the_wall_ahead_not_a_corner():
    # δh 1.5 m: cells of the wall ahead fall in the right region and fit y = a·x + b nearly
    # along y (|atan a| 70° > lost_slope 50°); that is no wall to starboard
    f = HorizontalFollower(HorizontalConfig(offset_m=1.5))
    sp = f.step(Est(d=1.5), Est(a=2.75, d=0.6), 0.0, 0.1, 0.0)
    assert f.mode == FOLLOW and sp.v == 0.3
    # the same distance with a lateral fit (atan 0.3 = 16.7°) is a corner: turn
    sp = f.step(Est(d=1.5), Est(a=0.3, d=0.6), 0.0, 0.1, 0.1)
    assert f.mode == TURN90 and sp.v == 0.0 and sp.r > 0
    assert f.events[-1] == ("turn90", {"right_d_m": 0.6})
    # 50° is the limit: tan(49°) counts, tan(51°) does not
    f.reset()
    f.step(Est(d=1.5), Est(a=math.tan(math.radians(51.0)), d=1.0), 0.0, 0.1, 0.0)
    assert f.mode == FOLLOW
    f.step(Est(d=1.5), Est(a=math.tan(math.radians(49.0)), d=1.0), 0.0, 0.1, 0.1)
    assert f.mode == TURN90


def test_turn_lead_fires_at_the_stopping_distance_of_the_sway():
    cfg = HorizontalConfig(offset_m=1.5, sway_speed_mps=0.3, turn_lead_s=1.2)
    f = HorizontalFollower(cfg)
    # the first step sways (within tolerance), so the lead is 1.2 s × 0.3 m/s = 0.36 m
    f.step(Est(d=1.5), NONE, 0.0, 0.1, 0.0)
    f.step(Est(d=1.5), Est(d=1.87), 0.0, 0.1, 0.1)
    assert f.mode == FOLLOW  # 1.87 > 1.86
    f.step(Est(d=1.5), Est(d=1.85), 0.0, 0.1, 0.2)
    assert f.mode == TURN90
    # not swaying (out of tolerance): no coasting, so no lead — the paper's δh
    f.reset()
    f.step(Est(d=2.5), NONE, 0.0, 0.1, 0.0)  # |e_hf| 1 m > 0.5 m: no sway
    f.step(Est(d=2.5), Est(d=1.6), 0.0, 0.1, 0.1)
    assert f.mode == FOLLOW
    f.step(Est(d=2.5), Est(d=1.45), 0.0, 0.1, 0.2)
    assert f.mode == TURN90
    # default: no lead
    g = HorizontalFollower(HorizontalConfig(offset_m=1.5))
    g.step(Est(d=1.5), NONE, 0.0, 0.1, 0.0)
    g.step(Est(d=1.5), Est(d=1.55), 0.0, 0.1, 0.1)
    assert g.mode == FOLLOW


def test_only_a_fresh_right_estimate_turns():
    # the paper's rule: a side wall seen once at 2.4 m, then lost from the right region
    # while the vehicle sways on, triggers no turn (the retired side-wall memory turned
    # here at 3 s, 0.9 m of sway at 0.3 m/s later); a fresh detection inside δh does
    cfg = HorizontalConfig(offset_m=1.5, sway_speed_mps=0.3)
    f = HorizontalFollower(cfg)
    sp = f.step(Est(d=1.5), Est(d=2.4), 0.0, 0.1, 0.0)
    assert f.mode == FOLLOW and sp.v == 0.3
    for k in range(1, 61):
        sp = f.step(Est(d=1.5), NONE, 0.0, 0.1, 0.1 * k)
        assert f.mode == FOLLOW and sp.v == 0.3
    assert not [e for e in f.events if e[0] == "turn90"]
    f.step(Est(d=1.5), Est(d=1.45), 0.0, 0.1, 6.2)
    assert f.mode == TURN90 and f.events[-1] == ("turn90", {"right_d_m": 1.45})


def test_a_recovery_re_entered_at_once_goes_on_with_its_sweep():
    # the pier, seed 14: the front detection flickers at a convex corner; a recovery swept
    # from zero again outlasted the next face's frontal view (113°, then a turn at 1.9 m)
    cfg = HorizontalConfig(offset_m=3.0, sway_speed_mps=0.3, recovery_min_sector_deg=30.0)
    f = HorizontalFollower(cfg)
    psi, t = 0.0, 0.0
    f.step(NONE, NONE, psi, 0.1, t)
    assert f.mode == RECOVERY
    while f.mode == RECOVERY:  # circle at −Vy/δh = −0.1 rad/s until 30° and frontal
        t = round(t + 0.1, 1)
        psi -= 0.01
        f.step(Est(d=3.0), NONE, psi, 0.1, t)
    assert f.mode == FOLLOW and f.events[-1][0] == "recovery_end"
    # lost again 0.6 s later, well within the 5.2 s a 30° sweep takes at δh 3 m, 0.3 m/s
    f.step(NONE, NONE, psi, 0.1, t + 0.6)
    kind, detail = f.events[-1]
    assert f.mode == RECOVERY and kind == "recovery_resume" and detail["swept_deg"] >= 30.0
    f.step(Est(d=3.0), NONE, psi - 0.01, 0.1, t + 0.7)  # frontal at once: it ends
    assert f.mode == FOLLOW
    # lost 6 s after it ended: a new recovery, swept from zero
    f.step(NONE, NONE, psi, 0.1, t + 6.8)
    assert f.events[-1][0] == "recovery_start"
    f.step(Est(d=3.0), NONE, psi - 0.01, 0.1, t + 6.9)
    assert f.mode == RECOVERY
