#!/usr/bin/env python3
"""Render a mesh coloured by its mean curvature H and write it as a PNG.

    python crates/python/examples/curvature_plot.py [MESH] [-o OUT.png] [--scheme S] [--up y|z]

MESH defaults to the bundled Spot (tests/data/spot.obj). Each face gets the mean of its
vertices' H on a diverging colour map centred on 0, clipped at the 2nd and 98th percentile of
|H| so that a few sharp features do not wash out the rest (H < 0 where the surface is convex
with outward normals, as on a sphere). Needs matplotlib (`pip install matplotlib`), which the
package itself does not.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import quadfit

REPO = Path(__file__).resolve().parents[3]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mesh", nargs="?", type=Path, default=REPO / "tests" / "data" / "spot.obj")
    parser.add_argument("-o", "--output", type=Path, default=Path("curvature.png"))
    parser.add_argument("--scheme", default="adaptive", choices=["adaptive", "paper", "cubic"])
    parser.add_argument("--up", default="y", choices=["y", "z"],
                        help="the mesh's up axis (y for most OBJ files, Spot included)")
    args = parser.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    V, F = quadfit.read_mesh(args.mesh)
    c = quadfit.curvature(V, F, scheme=args.scheme)
    face_h = c.H[F].mean(axis=1)
    limit = float(np.percentile(np.abs(c.H), 98)) or 1.0
    norm = matplotlib.colors.Normalize(vmin=-limit, vmax=limit)
    cmap = matplotlib.colormaps["coolwarm"]

    # Display coordinates, z up: a y-up mesh is turned by +90° about x, (x, y, z) -> (x, -z, y).
    P = V[:, [0, 2, 1]] * np.array([1.0, -1.0, 1.0]) if args.up == "y" else V
    # Light the faces a little so that the shape reads; colour carries H.
    a, b, d = P[F[:, 0]], P[F[:, 1]], P[F[:, 2]]
    n = np.cross(b - a, d - a)
    n /= np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
    light = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    shade = 0.55 + 0.45 * np.clip(n @ light, 0.0, 1.0)
    colors = cmap(norm(face_h))
    colors[:, :3] *= shade[:, None]

    fig = plt.figure(figsize=(7, 6), dpi=120)
    ax = fig.add_subplot(projection="3d")
    ax.add_collection3d(Poly3DCollection(P[F], facecolors=colors, edgecolors="none"))
    lo, hi = P.min(axis=0), P.max(axis=0)
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2
    for setter, c0 in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c0 - half, c0 + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=20, azim=-50)
    ax.set_axis_off()
    mappable = matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(mappable, ax=ax, shrink=0.7, label="mean curvature H")
    ax.set_title(f"{args.mesh.name}: H ({args.scheme} scheme, {len(V)} vertices)")
    fig.savefig(args.output, bbox_inches="tight")
    print(f"wrote {args.output} (H in [{c.H.min():.3g}, {c.H.max():.3g}], colour limit ±{limit:.3g})")


if __name__ == "__main__":
    main()
