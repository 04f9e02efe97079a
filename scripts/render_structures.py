"""Render generated structure worlds (auvcover.bathymetry.structures) to PNGs to look at them.

    .venv/bin/python scripts/render_structures.py -o /tmp/structures [--seeds 0,1] [--kinds wreck]

One PNG per (kind, seed): a shaded 3D view, the top view coloured by elevation and a side view
along the structure's long axis, with the mesh's triangles, holes and watertightness in the
title. A development aid, not part of the package (plots of the library live in report/).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from auvcover.bathymetry import structures  # noqa: E402


def render(kind: str, seed: int, out: Path) -> Path:
    st = structures.build(kind, seed)
    mesh, n = st.mesh, st.n_structure_faces
    s = structures.summarize(mesh)
    tri = mesh.triangles
    normals = mesh.face_normals
    light = np.array([0.4, -0.5, 0.77])
    shade = 0.35 + 0.65 * np.clip(normals @ (light / np.linalg.norm(light)), 0, 1)
    fig = plt.figure(figsize=(18, 6))
    ax = fig.add_subplot(1, 3, 1, projection="3d", computed_zorder=False)
    keep = np.arange(len(tri)) < n
    sea = np.flatnonzero(~keep)
    # the seabed close to the structure only, so the structure fills the view
    sv = mesh.vertices[np.unique(mesh.faces[:n])]
    lo, hi = sv.min(0), sv.max(0)
    sc = tri[sea].mean(axis=1)
    near = sea[np.all((sc[:, :2] > lo[:2] - 4) & (sc[:, :2] < hi[:2] + 4), axis=1)]
    show = np.concatenate([np.flatnonzero(keep), near])
    base = np.where(keep[show, None], [0.75, 0.62, 0.45], [0.55, 0.6, 0.7])
    pc = Poly3DCollection(tri[show], facecolors=base * shade[show, None], linewidths=0)
    ax.add_collection3d(pc)
    pad = np.array([4.0, 4.0, 0.5])
    ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
    ax.set_zlim(lo[2] - pad[2], hi[2] + pad[2])
    ax.set_box_aspect(hi - lo + 2 * pad)
    ax.view_init(elev=22, azim=-60)
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_zlabel("z [m]")
    ax2 = fig.add_subplot(1, 3, 2)
    v = mesh.vertices
    # painter's order: higher faces drawn last, so a deck hides the seabed under it
    order = np.argsort(v[mesh.faces, 2].mean(axis=1), kind="stable")
    tp = ax2.tripcolor(
        v[:, 0], v[:, 1], mesh.faces[order], v[:, 2], shading="gouraud", cmap="terrain"
    )
    fig.colorbar(tp, ax=ax2, label="z [m]")
    ax2.set_aspect("equal")
    ax2.set_title("top view (white: no data)")
    ax2.set_xlabel("east [m]")
    ax2.set_ylabel("north [m]")
    ax3 = fig.add_subplot(1, 3, 3)
    xy = sv[:, :2] - sv[:, :2].mean(0)
    _, _, vt = np.linalg.svd(xy, full_matrices=False)
    along = xy @ vt[0]
    ax3.scatter(along, sv[:, 2], s=0.05, c=sv[:, 2], cmap="viridis")
    ax3.set_aspect("equal")
    ax3.set_title("side view along the long axis (structure)")
    ax3.set_xlabel("along [m]")
    ax3.set_ylabel("z [m]")
    fig.suptitle(
        f"{kind} seed {seed}: {s.triangles} triangles, {s.holes} boundary loops, "
        f"{s.boundary_edges} boundary edges, watertight {s.watertight}, "
        f"roughness {st.roughness_m:g} m"
    )
    fig.tight_layout()
    path = out / f"{kind}_{seed}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--out", default="structures-png")
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--kinds", default=",".join(structures.KINDS))
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    for kind in a.kinds.split(","):
        for seed in (int(x) for x in a.seeds.split(",")):
            print(render(kind, seed, out))


if __name__ == "__main__":
    main()
