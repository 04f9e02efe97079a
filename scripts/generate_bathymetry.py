"""Write the embedded default worlds to ``bathymetry/`` (deterministic; see bathymetry/README.md).

Usage::

    python scripts/generate_bathymetry.py [--out bathymetry]

The geometry comes from :mod:`auvcover.bathymetry.synthetic`; running the script twice writes
byte-identical files.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

from auvcover.bathymetry import synthetic
from auvcover.fileio import atomic_write_text

log = logging.getLogger("generate_bathymetry")


def seamount_xyz() -> str:
    """The seamount as ``easting northing elevation`` rows (UTM 31N, elevation = −depth)."""
    north, east, depth = synthetic.seamount_grid()
    e0, n0, _ = synthetic.SEAMOUNT_ORIGIN
    gn, ge = np.meshgrid(north + n0, east + e0, indexing="ij")
    rows = np.column_stack([ge.ravel(), gn.ravel(), (-depth).ravel()])
    lines = [
        "# auvcover builtin seamount (l'Amarrador-like), WGS 84 / UTM 31N (EPSG:32631), "
        "0.4 m grid, z = elevation [m]",
        "easting northing elevation",
    ]
    body = "\n".join(f"{x:.2f} {y:.2f} {z:.3f}" for x, y, z in rows)
    return "\n".join(lines) + "\n" + body + "\n"


def obj_text(mesh, title: str) -> str:
    """Wavefront OBJ in local NED (x north, y east, z depth positive down), metres."""
    head = [
        f"# auvcover builtin {title}",
        "# frame: NED, x = north [m], y = east [m], z = depth [m] (positive down)",
        "# load with auvcover.bathymetry.load(path, file_frame='ned')",
    ]
    v = [f"v {a:.6f} {b:.6f} {c:.6f}" for a, b, c in np.asarray(mesh.vertices)]
    f = [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in np.asarray(mesh.faces)]
    return "\n".join(head + v + f) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=Path(__file__).resolve().parents[1] / "bathymetry"
    )
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    out: Path = args.out
    atomic_write_text(out / "seamount.xyz", seamount_xyz())
    atomic_write_text(out / "seamount.prj", synthetic.UTM31N_WKT + "\n")
    atomic_write_text(out / "pool.obj", obj_text(synthetic.pool_mesh(), "CIRS-blueprint pool"))
    atomic_write_text(out / "c_object.obj", obj_text(synthetic.c_object_mesh(), "C object"))
    atomic_write_text(out / "pier.obj", obj_text(synthetic.pier_mesh(), "box pier"))
    log.info("wrote seamount.xyz, seamount.prj, pool.obj, c_object.obj, pier.obj to %s", out)


if __name__ == "__main__":
    main()
