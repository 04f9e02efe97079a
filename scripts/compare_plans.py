"""Print every loop the planner makes on the shipped worlds and the shared real data.

Used to show that two dependency sets (e.g. manifold3d 3.x and 4.x) plan the same loops:
run it in each environment and diff the outputs. One line per loop: world, Ω, level depth,
closed/open, length to 1 mm, number of path vertices.

    .venv/bin/python scripts/compare_plans.py > plans-a.txt
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from auvcover.bathymetry import load
from auvcover.planning import plan
from auvcover.planning.types import PlanParams

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"

#: (source, load options, Ω values [m], plan options)
CASES = [
    ("bathymetry/seamount.xyz", {}, [3.0, 5.0, 10.0], {}),
    ("bathymetry/seamount.xyz", {}, [5.0], {"levels_m": (33.0, 31.0)}),
    (
        "bathymetry/pool.obj",
        {"file_frame": "ned"},
        [1.5],
        {"levels_m": (4.0,), "seabed_clearance_m": 1.0},
    ),
    ("builtin:pier", {}, [2.0, 3.0], {"levels_m": (4.0, 8.0, 12.0)}),
    ("builtin:c_object", {}, [2.0], {}),
    (
        str(SHARED / "cirs_tank/cirs_tank.obj"),
        {"file_frame": "ned"},
        [1.5],
        {"levels_m": (4.0,), "seabed_clearance_m": 1.0},
    ),
    (str(SHARED / "medes_islands/medes_bathy_10m_utm31n.asc"), {}, [5.0, 20.0], {}),
]


def main() -> int:
    for src, load_kw, omegas, options in CASES:
        path = src if src.startswith("builtin:") or Path(src).is_absolute() else ROOT / src
        if not str(path).startswith("builtin:") and not Path(path).exists():
            print(f"# missing {path}", file=sys.stderr)
            continue
        bathy = load(path, **load_kw)
        name = Path(str(path)).name
        for omega in omegas:
            params = PlanParams(offset_m=omega, aperture_rad=float(np.radians(60.0)), **options)
            try:
                cp = plan(bathy, params)
            except Exception as exc:  # noqa: BLE001 - a planning refusal is also a result
                print(f"{name} Ω={omega:g}: {type(exc).__name__}: {exc}")
                continue
            for lp in cp.loops:
                print(
                    f"{name} Ω={omega:g} z={lp.depth_m:.3f} "
                    f"{'closed' if lp.closed else 'open'} L={lp.length_m:.3f} n={len(lp.path)}"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
