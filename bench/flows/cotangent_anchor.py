#!/usr/bin/env python3
"""Linear cotangent anchors for the geometric flows, measured under a strict rule.

The anchors are the textbook linear schemes on the cotangent Laplacian:

  a. implicit cotangent MCF        (M - tau L) X' = M X          L, M at the current X
  b. conformalised MCF (KSB 2012)  (M - tau L0) X' = M X         L frozen at step 0, M current
  c. implicit bi-Laplacian         (M + tau L M^-1 L) X' = M X   L, M at the current X

L is the cotangent Laplacian (negative semi-definite, L_ij = (cot a + cot b)/2),
M the barycentric (lumped) mass, a third of the incident face areas.  The step
is scale-free: tau = tau_hat * (A / 4 pi) for the second-order anchors and
tau = tau_hat * (A / 4 pi)^2 for the bi-Laplacian, A the input's total area.

Strict rule: a run completes only if *every* step keeps the orientation of
every face (dot of its area vector after and before the step > 0) and all
positions stay finite.  A failing step ends the run; the table reports how
many steps were completed before it.

The input of every anchor is the mesh as repaired by quadfit itself
(`quadfit fair ... --steps 0 --repair`), so that the anchors and quadfit's
flows start from the same vertices and faces.

Usage:
    python3 bench/flows/cotangent_anchor.py [--quadfit PATH] [--meshes DIR] [--out FILE]
"""

import argparse
import datetime
import math
import os
import shlex
import subprocess
import sys

import numpy as np
import scipy
import scipy.sparse as sp
import scipy.sparse.linalg as spla

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

MESHES = ["beetle", "cow", "fandisk", "rocker-arm", "spot", "suzanne", "teapot", "woody"]

# (anchor, tau_hat, steps), in the order of the report.
RUNS = [
    ("mcf", 1e-5, 100),
    ("mcf", 1e-4, 10),
    ("mcf", 1e-4, 100),
    ("mcf", 1e-3, 10),
    ("mcf", 1e-3, 100),
    ("cmcf", 1e-5, 100),
    ("cmcf", 1e-4, 10),
    ("cmcf", 1e-4, 100),
    ("cmcf", 1e-3, 10),
    ("cmcf", 1e-3, 100),
    ("bilaplacian", 1e-7, 100),
    ("bilaplacian", 1e-6, 100),
    ("bilaplacian", 1e-4, 100),
]

ANCHOR_TITLES = {
    "mcf": "a. implicit cotangent MCF, (M − τL) X' = M X",
    "cmcf": "b. conformalised MCF (Kazhdan–Solomon–Ben-Chen 2012), (M − τL₀) X' = M X",
    "bilaplacian": "c. implicit cotangent bi-Laplacian, (M + τ L M⁻¹ L) X' = M X",
}


# --------------------------------------------------------------------------
# Input
# --------------------------------------------------------------------------

def repair(quadfit, mesh_path, out_path):
    """Write quadfit's repaired version of `mesh_path` to `out_path` (OBJ).

    Zero steps only write the repaired mesh; should a build refuse
    `--steps 0`, one step with a negligible τ is the fallback.
    """
    base = [quadfit, "fair", mesh_path, "-o", out_path, "--flow", "mcf", "--repair"]
    for extra in (["--steps", "0", "--dt", "1"], ["--steps", "1", "--dt", "1e-30"]):
        cmd = base + extra
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode == 0 and os.path.exists(out_path):
            return cmd
    raise RuntimeError(f"quadfit failed on {mesh_path}:\n{proc.stderr}")


def read_obj(path):
    """Vertices (N×3 float) and triangles (F×3 int, 0-based) of an OBJ's v/f lines."""
    verts, faces = [], []
    with open(path) as fh:
        for line in fh:
            tok = line.split()
            if not tok:
                continue
            if tok[0] == "v":
                verts.append([float(t) for t in tok[1:4]])
            elif tok[0] == "f":
                idx = [int(t.split("/")[0]) for t in tok[1:]]
                idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
                # Fan-triangulate polygons (quadfit writes triangles only).
                for k in range(1, len(idx) - 1):
                    faces.append([idx[0], idx[k], idx[k + 1]])
    return np.array(verts, dtype=float), np.array(faces, dtype=np.int64)


# --------------------------------------------------------------------------
# Discrete operators
# --------------------------------------------------------------------------

def area_vectors(X, F):
    """Per-face area vectors ½ (x1 − x0) × (x2 − x0)."""
    return 0.5 * np.cross(X[F[:, 1]] - X[F[:, 0]], X[F[:, 2]] - X[F[:, 0]])


def cotan_laplacian(X, F):
    """Cotangent Laplacian, negative semi-definite: L_ij = ½(cot α + cot β), L_ii = −Σ_j L_ij."""
    n = len(X)
    rows, cols, vals = [], [], []
    with np.errstate(divide="ignore", invalid="ignore"):
        # The angle at corner k faces the edge (i, j) = (k+1, k+2).
        for k in range(3):
            i, j, o = F[:, (k + 1) % 3], F[:, (k + 2) % 3], F[:, k]
            u, v = X[i] - X[o], X[j] - X[o]
            cot = np.einsum("ij,ij->i", u, v) / np.linalg.norm(np.cross(u, v), axis=1)
            rows += [i, j]
            cols += [j, i]
            vals += [0.5 * cot, 0.5 * cot]
    rows, cols, vals = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    W = sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    return W - sp.diags(np.asarray(W.sum(axis=1)).ravel())


def barycentric_mass(X, F):
    """Diagonal of the barycentric mass: a third of the incident face areas."""
    a = np.linalg.norm(area_vectors(X, F), axis=1)
    return np.bincount(F.ravel(), weights=np.repeat(a / 3.0, 3), minlength=len(X))


def boundary_vertices(F, n):
    """Boolean mask of the vertices on boundary edges (edges with one incident face)."""
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(e, axis=0, return_counts=True)
    mask = np.zeros(n, dtype=bool)
    mask[uniq[count == 1].ravel()] = True
    return mask


def one_ring_closure(mask, F):
    """`mask` plus every vertex sharing a face with a masked vertex."""
    out = mask.copy()
    touch = mask[F].any(axis=1)
    out[F[touch].ravel()] = True
    return out


# --------------------------------------------------------------------------
# Steps
# --------------------------------------------------------------------------

def with_identity_rows(A, fixed):
    """A with the rows of the fixed vertices replaced by identity rows."""
    free = sp.diags((~fixed).astype(float))
    return (free @ A + sp.diags(fixed.astype(float))).tocsc()


def step(anchor, X, F, tau, L0, fixed):
    """One linear step of `anchor` from positions X; returns X'."""
    m = barycentric_mass(X, F)
    M = sp.diags(m)
    if anchor == "mcf":
        A = M - tau * cotan_laplacian(X, F)
    elif anchor == "cmcf":
        A = M - tau * L0
    elif anchor == "bilaplacian":
        L = cotan_laplacian(X, F)
        with np.errstate(divide="ignore"):
            Minv = sp.diags(1.0 / m)
        A = M + tau * (L @ Minv @ L)
    else:
        raise ValueError(anchor)
    rhs = M @ X
    rhs[fixed] = X[fixed]  # identity rows keep the fixed positions
    A = with_identity_rows(A, fixed)
    if not np.all(np.isfinite(A.data)):
        return None
    try:
        return spla.splu(A).solve(rhs)
    except RuntimeError:  # exactly singular factor
        return None


def run(anchor, X0, F, A0, tau_hat, steps, boundary):
    """Run `steps` steps; returns (steps completed, failure reason or None)."""
    if anchor == "bilaplacian":
        tau = tau_hat * (A0 / (4 * math.pi)) ** 2
        fixed = one_ring_closure(boundary, F)  # C1 on open meshes
    else:
        tau = tau_hat * (A0 / (4 * math.pi))
        fixed = boundary  # C0 on open meshes
    L0 = cotan_laplacian(X0, F) if anchor == "cmcf" else None
    X = X0.copy()
    for k in range(steps):
        Xn = step(anchor, X, F, tau, L0, fixed)
        if Xn is None or not np.all(np.isfinite(Xn)):
            return k, "non-finite"
        before, after = area_vectors(X, F), area_vectors(Xn, F)
        if not np.all(np.einsum("ij,ij->i", after, before) > 0):
            return k, "flip"
        X = Xn
    return steps, None


# --------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------

def tables(results, meshes):
    """Markdown, one table per (anchor, τ̂, steps)."""
    out = []
    for anchor, tau_hat, steps in RUNS:
        res = [results[(anchor, tau_hat, steps, m)] for m in meshes]
        done = sum(k == steps for k, _ in res)
        out.append(f"### {ANCHOR_TITLES[anchor]} — τ̂ = {tau_hat:g}, {steps} steps\n")
        out.append("| " + " | ".join(meshes) + " |")
        out.append("|" + "---|" * len(meshes))
        cells = []
        for k, why in res:
            if k == steps:
                cells.append("done")
            else:
                cells.append(f"{k}" + ("" if why == "flip" else " (non-finite)"))
        out.append("| " + " | ".join(cells) + " |")
        out.append(f"\ncompletes on {done} of {len(meshes)}\n")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quadfit", default=os.path.join(REPO, "target", "release", "quadfit"))
    ap.add_argument("--meshes", default="/work/shared/data/meshes")
    ap.add_argument("--out", default=os.path.join(REPO, "bench", "flows", "ANCHORS.md"))
    ap.add_argument("--work", default="/tmp/anchor", help="directory for the repaired meshes")
    args = ap.parse_args()

    os.makedirs(args.work, exist_ok=True)
    meshes = [m for m in MESHES if os.path.exists(os.path.join(args.meshes, m + ".obj"))]

    results, info, repair_cmd = {}, [], None
    for name in meshes:
        path = os.path.join(args.work, name + ".obj")
        repair_cmd = repair(args.quadfit, os.path.join(args.meshes, name + ".obj"), path)
        X0, F = read_obj(path)
        A0 = float(np.linalg.norm(area_vectors(X0, F), axis=1).sum())
        boundary = boundary_vertices(F, len(X0))
        info.append((name, len(X0), len(F), A0, int(boundary.sum())))
        for anchor, tau_hat, steps in RUNS:
            results[(anchor, tau_hat, steps, name)] = run(anchor, X0, F, A0, tau_hat, steps, boundary)
            k, _ = results[(anchor, tau_hat, steps, name)]
            print(f"{name:11s} {anchor:12s} τ̂={tau_hat:g} {steps:3d} steps: {k}",
                  file=sys.stderr, flush=True)

    command = "python3 " + " ".join(shlex.quote(a) for a in [os.path.relpath(__file__, REPO)] + sys.argv[1:])
    shown_repair = " ".join(shlex.quote(a) for a in repair_cmd).replace(
        os.path.join(args.meshes, meshes[-1] + ".obj"), "MESH").replace(
        os.path.join(args.work, meshes[-1] + ".obj"), f"{args.work}/NAME.obj")
    mesh_rows = "\n".join(
        f"| {n} | {nv} | {nf} | {a:.6g} | {'closed' if nb == 0 else f'open ({nb} boundary vertices)'} |"
        for n, nv, nf, a, nb in info)

    doc = f"""# Linear cotangent anchors under the strict rule

Command: `{command}` (run from the repository root)
Date: {datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}
Python {sys.version.split()[0]}, numpy {np.__version__}, scipy {scipy.__version__}

## Method

Every mesh is first repaired by quadfit (`{shown_repair}`, zero steps write the repaired mesh),
so the anchors start from the vertices and faces quadfit's own flows see. L is the cotangent
Laplacian (negative semi-definite, L_ij = ½(cot α + cot β)) and M the barycentric lumped mass
(a third of the incident face areas), both recomputed from the current positions at every step,
except L in conformalised MCF, which is frozen at step 0 (no rescaling or recentring is applied).
The steps are scale-free: τ = τ̂·(A/4π) for the two MCF anchors and τ = τ̂·(A/4π)² for the
bi-Laplacian, A the input's total area. On open meshes the boundary vertices are fixed (C0) for
the MCF anchors, and the boundary vertices with their one-ring neighbours (C1) for the bi-Laplacian;
fixed vertices get identity rows and keep their positions. Each step is one sparse LU solve
(scipy `splu`) for the three coordinates. Strict rule: a run completes only if every step keeps
every face's orientation, dot(area vector after, area vector before) > 0 for every face, and all
positions stay finite. A cell gives the number of steps completed before the first failing step
(an orientation flip unless marked non-finite), or "done".

| mesh | vertices | faces | area A | boundary |
|---|---|---|---|---|
{mesh_rows}

## Results

{tables(results, meshes)}"""
    with open(args.out, "w") as fh:
        fh.write(doc)
    print(doc)


if __name__ == "__main__":
    main()
