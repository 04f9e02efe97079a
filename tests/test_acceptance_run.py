"""Acceptance of issue 4 (profile following and mission execution), measured on the built-in
worlds, the shared CIRS pool and the Medes Islands. Heavy: about 3 minutes on the 2-core
machine (the five seamount seeds take ~40 s, the Medes mission ~2 min)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from auvcover.mission.schema import load_mission
from auvcover.online import run
from auvcover.planfile import plan_file
from auvcover.planning import PlanParams
from auvcover.recording import Recorder, read_log
from auvcover.seeds import component_rngs
from auvcover.sim.world import load_world
from auvcover.testing import cirs_tank_mission, cirs_vertical_mission

SEEDS = (0, 1, 2, 3, 4)


@pytest.fixture(scope="module")
def seamount_runs(tmp_path_factory):
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    m = load_mission(repo / "missions" / "seamount.yaml")
    world = load_world(m.world, m.base_dir, component_rngs(m.seed)["world"])
    out = tmp_path_factory.mktemp("seamount")
    return [run(m, Recorder(out / f"s{s}.mcap"), seed=s, world=world) for s in SEEDS]


def test_seamount_loops_and_safety(seamount_runs):
    for res in seamount_runs:
        assert res.completed_loops == res.planned_loops == 2, res
        assert res.collisions == 0, res


def test_seamount_true_distance_bounds(seamount_runs):
    for res in seamount_runs:
        assert res.rms_true_error_m <= 0.5, res
        assert res.max_true_error_m <= 1.5, res


def test_seamount_planned_on_an_inaccurate_prior(repo, tmp_path):
    """The paper's premise: the prior is inaccurate and profile following corrects it. The
    seamount planned on a prior shifted 2 m south and 3 m east (``--set world.prior.*``),
    flown in the true world: same loops, same bounds (RMS 0.196 m, max 1.27 m measured)."""
    planned = plan_file(
        str(repo / "bathymetry" / "seamount.xyz"),
        PlanParams(offset_m=5.0, levels_m=(33.0, 31.0)),
        tmp_path / "m.yaml",
        overrides=["world.prior.offset_n_m=-2.0", "world.prior.offset_e_m=3.0"],
    )
    m = load_mission(planned.mission_path)
    assert np.hypot(*(np.asarray(m.plan.loops[0].start) - [29.386, 31.92])) > 3.5  # moved
    res = run(m, Recorder(tmp_path / "p.mcap"))
    assert res.completed_loops == 2 and res.collisions == 0, res
    assert res.max_true_error_m < 1.5 and res.rms_true_error_m < 0.25, res


def test_pier_recovery_at_each_convex_corner(repo, tmp_path):
    m = load_mission(repo / "missions" / "pier.yaml")
    res = run(m, Recorder(tmp_path / "pier.mcap"))
    assert res.completed_loops == 1 and res.collisions == 0 and not res.aborted
    assert res.max_true_error_m < 1.5
    log = read_log(tmp_path / "pier.mcap")
    corners = np.array([[-6.0, -3.0], [-6.0, 3.0], [6.0, 3.0], [6.0, -3.0]])
    starts = [e.t for e in log.events if e.kind == "recovery_start"]
    idx = np.searchsorted(log.t, starts).clip(0, len(log.t) - 1)
    where = log.true_pose[idx, :2]
    near = [np.min(np.linalg.norm(where - c, axis=1)) for c in corners]
    assert max(near) < 5.0, near  # a recovery began within 5 m of every corner


@pytest.mark.parametrize("seed", range(20))
def test_c_object_bottom_cliff_ceiling(repo, tmp_path, seed):
    """Paper §7.1 (Fig. 19/20): the whole C profile — seabed, the lower arm's front face and
    top, the back wall, the upper arm's underside (180° turn) out to the lip, the turn reverted,
    the upper arm's front face climbed and its top followed — on twenty seeds."""
    m = load_mission(repo / "missions" / "c_object.yaml")
    res = run(m, Recorder(tmp_path / "c.mcap"), seed=seed)
    assert res.completed_loops == 1 and res.collisions == 0, res
    log = read_log(tmp_path / "c.mcap")
    follow = log.state == "follow"
    seq = []
    for b in log.behaviour[follow]:
        if b in ("bottom", "cliff", "ceiling", "lip") and (not seq or seq[-1] != b):
            seq.append(b)
    first = [seq.index(b) for b in ("bottom", "cliff", "ceiling")]
    assert first == sorted(first), seq  # bottom, then cliff, then ceiling
    # the ceiling is followed once, to its lip, then the lip is rounded: face, then the top
    assert seq.count("ceiling") == 1, seq
    after = seq[seq.index("ceiling") :]
    assert after[:4] == ["ceiling", "lip", "cliff", "bottom"] and after[-1] == "bottom", seq
    assert set(after[4:]) <= {"cliff", "bottom"}, seq  # at most a blip at the top's edge
    turns = [e.detail["engage"] for e in log.events if e.kind == "ceiling_turn"]
    assert turns == [True, False], turns  # one turn under the ceiling, reverted at the lip
    # the cross-track hold keeps the vehicle on the transect's line (east 0) against the
    # current (0.03 m/s east would drift it 6 m)
    assert np.abs(log.true_pose[follow, 1]).max() < 1.0
    # the heading under the ceiling is the transect heading + 180°
    ceil = log.behaviour == "ceiling"
    psi = np.degrees(log.true_pose[ceil, 3])
    assert np.median(np.abs(((psi - m.transect.heading_deg) + 180) % 360 - 180)) > 170
    # the ceiling (upper arm's underside, 12 m) is left at its lip (north −4 m), past it
    lip = log.true_pose[(log.behaviour == "lip") & follow]
    assert lip[:, 0].max() < -4.0 and lip[:, 2].min() < 12.0, lip[[0, -1]]
    # the face is climbed south of the lip and the top (10 m, north −4…4 m) followed above it
    up = log.true_pose[(log.behaviour == "cliff") & follow & (log.true_pose[:, 2] < 12.0)]
    beside = up[up[:, 2] > 10.0]  # level with the face (10-12 m), not over its top edge
    assert beside[:, 0].max() < -4.0 and up[:, 2].min() < 10.0
    # the transect ends 19 m along the heading from its start, at north 3 m, on the top
    top = log.true_pose[(log.behaviour == "bottom") & follow & (log.true_pose[:, 2] < 10.0)]
    assert top[:, 0].min() < -3.0 and top[:, 0].max() > 2.0, top[[0, -1]]
    assert np.all(top[:, 2] > 7.0) and np.all(top[:, 2] < 9.6)
    # the paper's bound; the in-place turns are not scored (no δ in force while the
    # following plane sweeps sideways)
    assert res.max_true_error_m < 1.5 and res.rms_true_error_m < 0.35, res
    assert not np.isfinite(log.offset_m[log.behaviour == "turn180"]).any()
    # the lower arm's top edge is crested without dithering between bottom and cliff: the
    # ceiling comes within five bottom → cliff hand-overs and the transect within 225 s
    # (200-220 s on seeds 0-19; before the crest rule, up to 18 hand-overs and 399 s)
    assert seq.index("ceiling") <= 10 and res.sim_time_s < 225.0, (seq, res.sim_time_s)
    assert res.near_misses <= 2 and res.min_clearance_m > 0.35, res  # 0-2, 0.37-0.67 m


def test_determinism_full_mission(repo, tmp_path):
    m = load_mission(repo / "missions" / "c_object.yaml")
    m = dataclasses.replace(m, transect=dataclasses.replace(m.transect, length_m=15.0))
    a = run(m, Recorder(tmp_path / "a.mcap"), seed=7)
    b = run(m, Recorder(tmp_path / "b.mcap"), seed=7)
    assert (tmp_path / "a.mcap").read_bytes() == (tmp_path / "b.mcap").read_bytes()
    assert a.sim_time_s == b.sim_time_s and math.isfinite(a.rms_true_error_m)


def test_cirs_pool_two_laps(cirs_tank_obj, repo, tmp_path):
    """Paper §7.3 on the shared CIRS mesh: 4 m, δh 1.5 m, two laps, the four concave corners
    of each lap taken by the 90° turn. The plan is made on the CIRS mesh; every other section
    is the shipped tank set-up of missions/pool.yaml (no GPS or current indoors, sonar at the
    hull's bottom, tank-sized regions and closure; see the comments there)."""
    m = cirs_tank_mission(cirs_tank_obj, tmp_path, repo / "missions" / "pool.yaml")
    _check_pool_two_laps(m, tmp_path / "cirs.mcap")


@pytest.mark.parametrize("seed", [0, 14, 19, 24, 26, 27])
def test_shipped_pool_mission_two_laps(repo, tmp_path, seed):
    """The same acceptance on missions/pool.yaml as shipped (bathymetry/pool.obj blueprint).

    Seeds 14, 19, 24, 26 and 27 are the five of 0-29 that collided under the oracle back-off
    before the (since retired) side-wall memory: the side wall seen once, then lost from
    the right region for a sonar sweep. The safety filter and the paper's fresh-estimate
    turn now fly them without it."""
    m = load_mission(repo / "missions" / "pool.yaml")
    _check_pool_two_laps(m, tmp_path / "pool.mcap", seed)


def _check_pool_two_laps(m, path, seed=None):
    assert m.executor.laps == 2
    res = run(m, Recorder(path), seed=seed)
    assert res.completed_loops == res.planned_loops == 1 and not res.aborted, res
    assert res.collisions == 0, res
    assert res.max_true_error_m <= 1.0, res
    log = read_log(path)
    assert sum(e.kind == "loop_complete" for e in log.events) == 2
    # every concave corner, in each of the two laps, by one 90° turn and no other turn
    assert res.turn90 == 8, res
    corners = np.asarray(m.plan.loops[0].path)[1:-1]  # the path's four corners
    assert len(corners) == 4
    starts = [e.t for e in log.events if e.kind == "turn90"]
    where = log.true_pose[np.searchsorted(log.t, starts).clip(0, len(log.t) - 1), :2]
    dist = np.linalg.norm(where[:, None, :] - corners[None], axis=2)
    assert np.bincount(dist.argmin(axis=1), minlength=4).tolist() == [2, 2, 2, 2]
    assert dist.min(axis=1).max() < 1.2, dist.min(axis=1)


@pytest.mark.parametrize("seed", [0, 1, 2, 24])
def test_pool_vertical_along_the_v_bottom(repo, tmp_path, seed):
    """Paper §7.3 (Fig. 22), on missions/pool_vertical.yaml as shipped: δv = 2 m along the
    pool's V bottom, down the south ramp, over the 5 m flat, up the north ramp.

    Seed 24 is the one of 0-29 where, before the receding-cliff rule of the multiplexer,
    cone returns above the south ramp were handed over to as a cliff 20 times (max 1.06 m)."""
    _check_pool_vertical(load_mission(repo / "missions" / "pool_vertical.yaml"), tmp_path, seed)


def test_cirs_pool_vertical_along_the_v_bottom(cirs_tank_obj, repo, tmp_path):
    """The same transect on the shared CIRS mesh (its ramps are rounded at both ends)."""
    m = cirs_vertical_mission(cirs_tank_obj, repo / "missions" / "pool_vertical.yaml")
    _check_pool_vertical(m, tmp_path, 0)


def _check_pool_vertical(m, tmp_path, seed):
    res = run(m, Recorder(tmp_path / "pv.mcap"), seed=seed)
    assert res.completed_loops == 1 and not res.aborted, res
    assert res.collisions == 0 and res.near_misses == 0 and res.min_clearance_m > 0.7, res
    # the pool bound is 1 m; keeping the perpendicular distance (the vehicle cannot pitch to
    # the 45° ramps) gives RMS 0.09-0.16 m, max 0.17-0.37 m on seeds 0-4 (was 0.36 / 0.67 m)
    assert res.max_true_error_m <= 0.5 and res.rms_true_error_m < 0.2, res
    log = read_log(tmp_path / "pv.mcap")
    follow = log.state == "follow"
    seq = [
        b
        for i, b in enumerate(log.behaviour[follow])
        if i == 0 or b != log.behaviour[follow][i - 1]
    ]
    # the bottom down the south ramp and over the flat, the north ramp ahead as a cliff
    seq = [b for b in seq if b != "search"]
    assert seq[0] == "bottom" and len(seq) <= 6, seq
    cliff = log.true_pose[follow & (log.behaviour == "cliff")]
    # from 1.4 m short of the north ramp, and up it; the sonar also sees that ramp from the
    # start (the paper's confusion): on seed 2 the cliff region takes it for a cliff for 0.6 s
    # at the foot of the south ramp
    assert np.mean(cliff[:, 0] > 0.5) > 0.9, cliff[:, 0]
    p = log.true_pose[follow]
    flat = np.abs(p[:, 0]) < 1.0  # over the 5 m flat (|north| < 1.9 m): δv above it
    assert abs(np.median(p[flat, 2]) - 3.0) < 0.1 and np.all(np.abs(p[flat, 2] - 3.0) < 0.4)
    # on the ramps too the nearest distance is δv
    ramp = np.abs(p[:, 0]) > 2.5
    td = log.true_distance_m[follow][ramp]
    assert abs(np.median(td) - 2.0) < 0.15, np.median(td)
    assert p[:, 0].max() >= 3.5 - 0.1  # the transect ends 7 m along, over the north ramp


def test_medes_islands_flown_end_to_end(medes_asc, tmp_path):
    """Real data: the Medes Islands planned at Ω = 20 m (the main island's 3.8 km loop and
    the islet) and flown in the simulator, whose true world is the same grid with its
    no-data as land. Both loops close without a collision (about 2 min).

    Near misses: 0 on the manifold3d offsets, 7 (min clearance 0.44 m) since the Ω offset
    is a GEOS buffer whose paths differ by millimetres; so small a change flipping the
    count is the fragility issue 13 (sensor-based safety) is about. Bound here by what is
    measured until that lands."""
    planned = plan_file(str(medes_asc), PlanParams(offset_m=20.0), tmp_path / "medes.yaml")
    m = load_mission(planned.mission_path)
    assert m.sonar.max_range_m == 32.0  # set by plan: 1.5 Ω + the hull length
    res = run(m, None)
    assert res.completed_loops == res.planned_loops == 2, res
    assert res.collisions == 0 and res.near_misses <= 7, res
    assert res.min_clearance_m > 0.4
    # δh = 20 m along a real coastline with inlets: metres, not the pool's decimetres
    assert res.rms_true_error_m < 4.0, res
