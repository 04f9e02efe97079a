"""Time bathymetry reading: XYZ parse + grid detection of a 1000 × 1000 grid vs np.loadtxt.

Run: ``python benchmarks/bench_bathymetry_load.py`` (prints wall times in seconds).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from auvcover import bathymetry


def main() -> None:
    rng = np.random.default_rng(0)
    n = 1000
    e, nn = np.meshgrid(500000.0 + np.arange(n), 4600000.0 + np.arange(n))
    z = -50.0 + rng.normal(size=e.shape)
    order = rng.permutation(e.size)
    rows = np.column_stack([e.ravel(), nn.ravel(), z.ravel()])[order]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "grid.xyz"
        np.savetxt(path, rows, fmt="%.2f %.2f %.3f", header="x y z", comments="")
        size_mb = path.stat().st_size / 1e6
        t0 = time.perf_counter()
        np.loadtxt(path, skiprows=1)
        t_loadtxt = time.perf_counter() - t0
        t0 = time.perf_counter()
        b = bathymetry.load(path)
        t_load = time.perf_counter() - t0
        t0 = time.perf_counter()
        mesh = bathymetry.solid_mesh(b)
        t_solid = time.perf_counter() - t0
    print(f"XYZ {size_mb:.1f} MB, 1M shuffled rows")
    print(f"np.loadtxt                       {t_loadtxt:6.3f} s")
    print(f"bathymetry.load (parse + grid)   {t_load:6.3f} s  (+{t_load - t_loadtxt:.3f} s)")
    print(f"solid_mesh ({len(mesh.faces)} faces)     {t_solid:6.3f} s")
    t0 = time.perf_counter()
    for _ in range(10):
        bathymetry.synthetic.seamount_grid()
    print(f"seamount_grid                    {(time.perf_counter() - t0) / 10:6.3f} s")


if __name__ == "__main__":
    main()
