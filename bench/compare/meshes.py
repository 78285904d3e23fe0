#!/usr/bin/env python3
"""Random-point meshes of the comparison (issue 12), added to a directory written by
`compare_quadfit generate`.

    python meshes.py random DIR [--quick]

Writes, like the Rust generator, NAME.V.npy (N x 3 float64), NAME.F.npy (M x 3 int32, counter-
clockwise seen from outside) and NAME.exact.npy (N x 4 float64: exact H, K, k1 >= k2 in quadfit's
convention, outward normals, H = (k1 + k2)/2, unit sphere H = -1) and appends the meshes to
DIR/meshes.json:

| name | mesh | vertices |
|---|---|---|
| random_sphere    | N uniformly random points on the unit sphere (numpy default_rng(seed 1), normalized standard normals), triangulated by scipy.spatial.ConvexHull | 163 842 |
| random_ellipsoid | the same construction with seed 2, mapped by (x, y, z) -> (a x, b y, c z), (a, b, c) = (1, 0.8, 0.6) | 163 842 |

With --quick: random_sphere_small and random_ellipsoid_small, 10 242 points each.

The hull's triangles are oriented outward (the origin is inside, so a face is flipped when
(b - a) x (c - a) . (a + b + c) < 0); the linear map has positive determinant and keeps that
orientation. Every point is a hull vertex (checked). The vertices lie exactly on the surface.

Exact curvature of the ellipsoid F = x^2/a^2 + y^2/b^2 + z^2/c^2 = 1 at a point p of it, with
g = (x/a^2, y/b^2, z/c^2) and q = |g|^2:
  K = 1 / (a^2 b^2 c^2 q^2),   H = (|p|^2 - a^2 - b^2 - c^2) / (2 a^2 b^2 c^2 q^(3/2))
(negative with the outward normal); k1 >= k2 are the eigenvalues of the shape operator
S = -P (Hess F) P / |grad F| on the tangent plane (computed independently of H and K, which is
checked: |(k1 + k2)/2 - H| and |k1 k2 - K| below 1e-9).  `compare_quadfit check-exact DIR`
compares all of this with quadfit's own `Ellipsoid` and `Sphere` (run.sh runs it).
"""

import argparse
import json
import os
import sys

import numpy as np

AXES = (1.0, 0.8, 0.6)  # the ellipsoid of the convergence study (src/convergence.rs)


def random_hull(n, seed):
    """n uniformly random points of the unit sphere and their convex hull, faces outward."""
    from scipy.spatial import ConvexHull
    rng = np.random.default_rng(seed)
    x = rng.standard_normal((n, 3))
    x /= np.linalg.norm(x, axis=1)[:, None]
    hull = ConvexHull(x)
    f = hull.simplices.astype(np.int64)
    a, b, c = x[f[:, 0]], x[f[:, 1]], x[f[:, 2]]
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) < 0
    f[inward] = f[inward][:, [0, 2, 1]]
    used = np.unique(f)
    if used.size != n:
        raise SystemExit(f"meshes.py: {n - used.size} of {n} points are not hull vertices (seed {seed})")
    return x, f


def ellipsoid_exact(p, axes):
    """Exact H, K, k1, k2 (N x 4) of the ellipsoid with semi-axes `axes` at the points p on it."""
    a, b, c = axes
    d = np.array([1 / a**2, 1 / b**2, 1 / c**2])
    g = p * d
    q = np.einsum("ij,ij->i", g, g)
    abc2 = (a * b * c) ** 2
    K = 1.0 / (abc2 * q**2)
    H = (np.einsum("ij,ij->i", p, p) - a * a - b * b - c * c) / (2 * abc2 * q**1.5)
    # Shape operator on an orthonormal tangent frame (t1, t2): S_ij = -t_i . (Hess F) t_j / |grad F|.
    n = g / np.sqrt(q)[:, None]
    helper = np.eye(3)[np.argmin(np.abs(n), axis=1)]
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    t2 = np.cross(n, t1)
    hess = 2 * d
    grad_norm = 2 * np.sqrt(q)
    s11 = -np.einsum("ij,j,ij->i", t1, hess, t1) / grad_norm
    s12 = -np.einsum("ij,j,ij->i", t1, hess, t2) / grad_norm
    s22 = -np.einsum("ij,j,ij->i", t2, hess, t2) / grad_norm
    S = np.stack([np.stack([s11, s12], -1), np.stack([s12, s22], -1)], -2)
    ev = np.linalg.eigvalsh(S)  # ascending
    k2, k1 = ev[:, 0], ev[:, 1]
    assert np.max(np.abs((k1 + k2) / 2 - H)) < 1e-9, "shape operator disagrees with the closed-form H"
    assert np.max(np.abs(k1 * k2 - K)) < 1e-9, "shape operator disagrees with the closed-form K"
    return np.stack([H, K, k1, k2], axis=1)


def write(dir_, name, V, F, exact):
    stem = os.path.join(dir_, name)
    np.save(stem + ".V.npy", np.ascontiguousarray(V, dtype="<f8"))
    np.save(stem + ".F.npy", np.ascontiguousarray(F, dtype="<i4"))
    np.save(stem + ".exact.npy", np.ascontiguousarray(exact, dtype="<f8"))


def random_meshes(dir_, quick):
    n = 10_242 if quick else 163_842
    suffix = "_small" if quick else ""
    entries = []

    x, f = random_hull(n, seed=1)
    ones = np.ones(n)
    write(dir_, "random_sphere" + suffix, x, f, np.stack([-ones, ones, -ones, -ones], axis=1))
    entries.append({"name": "random_sphere" + suffix, "family": "random_sphere", "jobs": "accuracy",
                    "surface": "sphere", "vertices": n, "faces": int(f.shape[0]),
                    "description": f"{n} uniformly random points on the unit sphere (seed 1), "
                                   "scipy ConvexHull, faces outward"})

    x, f = random_hull(n, seed=2)
    p = x * np.array(AXES)
    write(dir_, "random_ellipsoid" + suffix, p, f, ellipsoid_exact(p, AXES))
    entries.append({"name": "random_ellipsoid" + suffix, "family": "random_ellipsoid", "jobs": "accuracy",
                    "surface": "ellipsoid", "vertices": n, "faces": int(f.shape[0]),
                    "description": f"{n} uniformly random points on the unit sphere (seed 2), "
                                   "scipy ConvexHull, faces outward, mapped by (x, y, z) -> "
                                   f"({AXES[0]:g} x, {AXES[1]:g} y, {AXES[2]:g} z)"})

    index = os.path.join(dir_, "meshes.json")
    meshes = []
    if os.path.exists(index):
        with open(index) as fh:
            meshes = [m for m in json.load(fh) if m["name"] not in {e["name"] for e in entries}]
    meshes += entries
    with open(index, "w") as fh:  # one flat object a line, like the Rust generator
        fh.write("[\n" + ",\n".join("  " + json.dumps(m) for m in meshes) + "\n]\n")
    for e in entries:
        print(f"{e['name']}: {e['vertices']} vertices, {e['faces']} faces", file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("random")
    r.add_argument("dir")
    r.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    random_meshes(a.dir, a.quick)


if __name__ == "__main__":
    main()
