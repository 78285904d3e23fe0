#!/usr/bin/env python3
"""Where surface diffusion takes W on the two shared meshes where it does not lower it by 30%.

docs/design.md 4.4, "Where surface diffusion comes to rest". Two experiments, every run
`quadfit fair MESH --repair --relative-dt --flow surface-diffusion` (energy steps,
redistribution on) with `--log`:

* **teapot, long runs at τ̂ = 1e-3** with `--fix-boundary c1` (the issue's protocol for
  fourth-order flows on open meshes, 300 steps) and `c0` (the bench's, 60 steps): the area and
  W (`willmore_energy`) at the first and last step, how much the area still moves over the last
  10 steps, and W split into the boundary vertices, the ring next to them and the rest (each
  `A_i H_i²`, `A_i` the barycentric area, `H_i` a fresh fit of the state with `fair`'s scheme
  for the area flows, adaptive, as the log computes it).
* **cow, 100 steps at τ̂ = 1e-7, 1e-6, 1e-4** (and Willmore flow at 1e-6 for comparison):
  the tail's radius (the vertices reached from the tail's tip, vertex 2811, through vertices
  with x < −3.45; mean distance to the axis of their principal direction in four slices
  between the 10/30/50/70/90 % quantiles along it) and W split into the horn tips' 2-rings
  (the two valence-10 vertices 1989 and 2170 with the largest W), the tail, and the rest.

Usage: python3 bench/flows/sd_rest.py [--quadfit PATH] [--meshes DIR] [--out FILE]
Writes a markdown report (default bench/flows/SD_REST.md). numpy is needed.
"""
import collections, csv, datetime, os, subprocess, tempfile

import numpy as np

from shared_meshes import bench_arguments, vertex_willmore


def fair(quadfit, mesh, out, flow, tau, steps, work, extra=()):
    log = os.path.join(work, os.path.basename(out) + ".csv")
    cmd = [quadfit, "fair", mesh, "-o", out, "--flow", flow, "--steps", str(steps), "--dt", tau,
           "--relative-dt", "--repair", "--log", log, *extra]
    subprocess.run(cmd, check=True, capture_output=True)
    return list(csv.DictReader(open(log)))


def adaptive_willmore(quadfit, ply, work):
    """`A_i H_i²` per vertex with the adaptive fit, as the area flows' log; positions, faces."""
    return vertex_willmore(quadfit, ply, work, "adaptive")


def neighbours(faces, n):
    nb = [set() for _ in range(n)]
    edges = collections.Counter()
    for f in faces:
        for i in range(3):
            u, w = f[i], f[(i + 1) % 3]
            nb[u].add(w)
            nb[w].add(u)
            edges[(min(u, w), max(u, w))] += 1
    boundary = {v for e, k in edges.items() if k == 1 for v in e}
    return nb, boundary


def mask(n, vertices):
    m = np.zeros(n, dtype=bool)
    m[list(vertices)] = True
    return m


def teapot(args, work, out):
    mesh = os.path.join(args.meshes, "teapot.obj")
    start = os.path.join(work, "teapot-0.ply")
    fair(args.quadfit, mesh, start, "surface-diffusion", "1e-3", 0, work, ["--fix-boundary", "c0"])
    w0, x0, faces = adaptive_willmore(args.quadfit, start, work)
    nb, boundary = neighbours(faces, len(x0))
    ring = set().union(*[nb[v] for v in boundary]) - boundary
    parts = {"boundary": mask(len(x0), boundary), "next ring": mask(len(x0), ring)}
    parts["rest"] = ~(parts["boundary"] | parts["next ring"])
    out.append("## teapot, surface diffusion at τ̂ = 1e-3\n")
    out.append("| fix | steps | area first → last | area moved in the last 10 steps | W first → last "
               "| W of the boundary / next ring / rest, first → last |")
    out.append("|---|---|---|---|---|---|")
    for fix, steps in (("c1", 300), ("c0", 60)):
        ply = os.path.join(work, f"teapot-{fix}.ply")
        rows = fair(args.quadfit, mesh, ply, "surface-diffusion", "1e-3", steps, work,
                    ["--fix-boundary", fix])
        area = [float(r["area"]) for r in rows]
        w = [float(r["willmore_energy"]) for r in rows]
        w1, _, _ = adaptive_willmore(args.quadfit, ply, work)
        split = " / ".join(f"{w0[m].sum():.1f} → {w1[m].sum():.1f}" for m in parts.values())
        out.append(f"| {fix} | {steps} | {area[0]:.4f} → {area[-1]:.4f} | "
                   f"{(area[-11] - area[-1]) / area[-1]:.1e} | {w[0]:.1f} → {w[-1]:.1f} | {split} |")
    out.append("")


def tail_radii(x, tail):
    t = x[tail]
    centre = t.mean(axis=0)
    axis = np.linalg.svd(t - centre)[2][0]
    along = (t - centre) @ axis
    perp = (t - centre) - np.outer(along, axis)
    q = np.percentile(along, [10, 30, 50, 70, 90])
    radii = []
    for lo, hi in zip(q[:-1], q[1:]):
        p = perp[(along >= lo) & (along < hi)]
        radii.append(np.linalg.norm(p - p.mean(axis=0), axis=1).mean())
    return radii


def cow(args, work, out):
    mesh = os.path.join(args.meshes, "cow.obj")
    start = os.path.join(work, "cow-0.ply")
    fair(args.quadfit, mesh, start, "surface-diffusion", "1e-7", 0, work)
    w0, x0, faces = adaptive_willmore(args.quadfit, start, work)
    nb, _ = neighbours(faces, len(x0))
    tail, front = {2811}, [2811]
    while front:
        front = [u for v in front for u in nb[v] if u not in tail and x0[u, 0] < -3.45]
        tail.update(front)
    horns = {1989, 2170}
    for _ in range(2):
        horns |= set().union(*[nb[v] for v in horns])
    parts = {"horn tips' 2-rings": mask(len(x0), horns), "tail": mask(len(x0), tail)}
    parts["rest"] = ~(parts["horn tips' 2-rings"] | parts["tail"])
    out.append("## cow, 100 steps\n")
    out.append(f"Tail: {len(tail)} vertices; horn tips' 2-rings: {len(horns)}.\n")
    out.append("| flow | τ̂ | area first → last | W first → last | W of the horn tips' 2-rings "
               "/ tail / rest | tail radius, four slices from the tip |")
    out.append("|---|---|---|---|---|---|")
    radius0 = " ".join(f"{r:.3f}" for r in tail_radii(x0, sorted(tail)))
    split0 = " / ".join(f"{w0[m].sum():.1f}" for m in parts.values())
    out.append(f"| input | | | {w0.sum():.1f} | {split0} | {radius0} |")
    for flow, tau in (("surface-diffusion", "1e-7"), ("surface-diffusion", "1e-6"),
                      ("surface-diffusion", "1e-4"), ("willmore", "1e-6")):
        ply = os.path.join(work, f"cow-{flow}-{tau}.ply")
        rows = fair(args.quadfit, mesh, ply, flow, tau, 100, work)
        area = [float(r["area"]) for r in rows]
        w = [float(r["willmore_energy"]) for r in rows]
        w1, x1, _ = adaptive_willmore(args.quadfit, ply, work)
        split = " / ".join(f"{w1[m].sum():.1f}" for m in parts.values())
        radius = " ".join(f"{r:.3f}" for r in tail_radii(x1, sorted(tail)))
        out.append(f"| {flow} | {tau} | {area[0]:.2f} → {area[-1]:.2f} | {w[0]:.1f} → {w[-1]:.1f} "
                   f"| {split} | {radius} |")
    out.append("")


def main():
    args, root = bench_arguments("SD_REST.md")
    commit = subprocess.run(["git", "-C", root, "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    out = ["# Where surface diffusion takes W (teapot, cow)\n",
           f"`python3 bench/flows/sd_rest.py` at commit {commit}, {datetime.date.today()}; "
           "method in the script's docstring.\n"]
    with tempfile.TemporaryDirectory() as work:
        teapot(args, work, out)
        cow(args, work, out)
    open(args.out, "w").write("\n".join(out))
    print("\n".join(out))


if __name__ == "__main__":
    main()
