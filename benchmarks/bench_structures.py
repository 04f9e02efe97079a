"""Generated structure worlds: size, holes, generation time and what `plan` makes of them.

    .venv/bin/python benchmarks/bench_structures.py [--seeds 0-5] [--kinds wreck,reef]

For each (kind, seed): triangles, boundary loops, generation time [s], and the loops planned
at default options with Ω 5 and 3 m on the written .ply (or the planner's one-line error);
then, per kind, how many worlds gave at least one loop at each Ω.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from auvcover.bathymetry import load, structures
from auvcover.errors import AuvcoverError
from auvcover.planning import plan
from auvcover.planning.types import PlanParams

OMEGAS_M = (5.0, 3.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-5", help="A-B, inclusive")
    ap.add_argument("--kinds", default=",".join(structures.KINDS))
    a = ap.parse_args()
    lo, hi = (int(x) for x in a.seeds.split("-"))
    out = Path(tempfile.mkdtemp(prefix="structures-"))
    ok = {}
    for kind in a.kinds.split(","):
        for seed in range(lo, hi + 1):
            t0 = time.perf_counter()
            mesh = structures.generate(kind, seed)
            path = out / f"{kind}_{seed}.ply"
            path.write_bytes(structures.export_bytes(mesh, ".ply"))
            gen_s = time.perf_counter() - t0
            s = structures.summarize(mesh)
            cells = []
            b = load(path)
            for omega in OMEGAS_M:
                try:
                    cp = plan(b, PlanParams(offset_m=omega))
                    n = len(cp.loops)
                    cells.append(
                        f"Ω {omega:g}: {n} loop(s) at {[round(lp.depth_m, 1) for lp in cp.loops]}"
                    )
                except AuvcoverError as exc:
                    n = 0
                    cells.append(f"Ω {omega:g}: none ({exc.where})")
                ok.setdefault((kind, omega), []).append(n > 0)
            print(
                f"{kind:10s} {seed:3d} {s.triangles:7d} tri {s.holes:3d} holes "
                f"gen {gen_s:5.1f} s | " + " | ".join(cells),
                flush=True,
            )
    print()
    for (kind, omega), flags in ok.items():
        print(f"{kind:10s} Ω {omega:g} m: {sum(flags)}/{len(flags)} worlds with >= 1 loop")


if __name__ == "__main__":
    main()
