#!/usr/bin/env python3
"""The flows of `quadfit fair` on the eight shared meshes, as a new user runs them.

Every run is `quadfit fair MESH --repair --relative-dt --dt TAU_HAT --steps N --log LOG`
(energy steps, tangential redistribution on: the defaults), with `--fix-boundary c0` on the
open meshes (beetle, suzanne, teapot, woody). For each run the log is read back and checked:

* exit status 0;
* the `energy` column never rises;
* no face inverts between consecutive steps (frames of every step are compared);
* `willmore_energy` lowered by at least 30% (fourth-order flows; flat woody excepted);
* for the curvature flows, whose `willmore_energy` is their own energy, also `Σ A_i H_i²` of a
  fresh fit with `quadfit curvature`'s default (corrected) scheme of the repaired input and of
  the output lowered by at least 30% (flat woody excepted);
* `min_angle` of the last step at least 0.8 of the input's;
* surface diffusion: volume of the closed meshes within 0.5%.

Usage: python3 bench/flows/shared_meshes.py [--quadfit PATH] [--meshes DIR] [--out FILE]
       [--flows willmore,mcf,...]
Writes a markdown table (default bench/flows/RESULTS.md). numpy is needed for the face check.
`--flows` runs only the rows of those flows (all by default).
"""
import argparse, csv, datetime, functools, os, struct, subprocess, sys, tempfile, time

MESHES = ["beetle", "cow", "fandisk", "rocker-arm", "spot", "suzanne", "teapot", "woody"]
OPEN = {"beetle", "suzanne", "teapot", "woody"}
FLAT = {"woody"}
RUNS = [("willmore", t, 100) for t in ("1e-7", "1e-6", "1e-4")] + \
       [("surface-diffusion", t, 100) for t in ("1e-7", "1e-6", "1e-4")] + \
       [("mcf", "1e-5", 100), ("mcf", "1e-4", 10), ("mcf", "1e-4", 100),
        ("mcf", "1e-3", 10), ("mcf", "1e-3", 100)]


def read_ply_positions(path):
    """Vertex positions of a binary little-endian PLY written by quadfit (x, y, z doubles)."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    n = next(int(l.split()[2]) for l in header if l.startswith("element vertex"))
    props = [l.split() for l in header if l.startswith("property")]
    vertex_props = []
    for l in header:
        if l.startswith("element face"):
            break
        if l.startswith("property"):
            vertex_props.append(l.split()[1])
    size = {"double": 8, "float": 4}
    stride = sum(size[t] for t in vertex_props)
    out = []
    for i in range(n):
        base = end + i * stride
        out.append(struct.unpack_from("<ddd", data, base))
    faces = []
    off = end + n * stride
    m = next(int(l.split()[2]) for l in header if l.startswith("element face"))
    for _ in range(m):
        k = data[off]
        faces.append(struct.unpack_from("<3I", data, off + 1))
        off += 1 + 4 * k
    return out, faces


def vertex_willmore(quadfit, ply, work, scheme=None):
    """`A_i H_i²` per vertex of `ply` by a fresh `quadfit curvature` fit (its default scheme,
    corrected, unless `scheme` is given), `A_i` a third of the incident faces' areas; with the
    positions and faces as numpy arrays."""
    import numpy as np
    csv_path = os.path.join(work, "fresh-curvature.csv")
    cmd = [quadfit, "curvature", ply, "-o", csv_path] + (["--scheme", scheme] if scheme else [])
    subprocess.run(cmd, check=True, capture_output=True)
    h = np.loadtxt(csv_path, delimiter=",", skiprows=1, usecols=0, ndmin=1)
    pos, faces = read_ply_positions(ply)
    f = np.asarray(faces)
    area = 0.5 * np.linalg.norm(area_vectors(pos, faces), axis=1)
    a = np.zeros(len(pos))
    for k in range(3):
        np.add.at(a, f[:, k], area / 3)
    return a * h * h, np.asarray(pos), f


def fresh_willmore(quadfit, ply, work):
    """`Σ_i A_i H_i²` of `ply` by a fresh corrected fit: W measured independently of the flow's
    own fits."""
    return float(vertex_willmore(quadfit, ply, work)[0].sum())


def area_vectors(positions, faces):
    import numpy as np
    p = np.asarray(positions)
    f = np.asarray(faces)
    return np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]])


@functools.lru_cache(maxsize=None)
def start_willmore(quadfit, mesh_path, name, work):
    """[`fresh_willmore`] of the repaired input, as `fair` starts from it (zero steps; the same
    for every flow and step of a mesh)."""
    first = os.path.join(work, name + "-start.ply")
    subprocess.run([quadfit, "fair", mesh_path, "-o", first, "--flow", "mcf", "--steps", "0",
                    "--dt", "1", "--repair"], capture_output=True)
    return fresh_willmore(quadfit, first, work) if os.path.exists(first) else float("nan")


def run(quadfit, mesh_path, name, flow, tau, steps, work):
    tag = f"{name}-{flow}-{tau}-{steps}"
    log = os.path.join(work, tag + ".csv")
    frames = os.path.join(work, tag + "-frames")
    cmd = [quadfit, "fair", mesh_path, "-o", os.path.join(work, tag + ".ply"), "--flow", flow,
           "--steps", str(steps), "--dt", tau, "--relative-dt", "--repair", "--log", log,
           "--every", "1", "--frames", frames]
    if name in OPEN:
        cmd += ["--fix-boundary", "c0"]
    start = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    seconds = time.time() - start
    rows = list(csv.DictReader(open(log))) if os.path.exists(log) else []
    energy = [float(r["energy"]) for r in rows]
    w = [float(r["willmore_energy"]) for r in rows]
    angle = [float(r["min_angle"]) for r in rows]
    volume = [float(r["volume"]) for r in rows if r["volume"]]
    rises = sum(1 for a, b in zip(energy, energy[1:]) if b > a)
    inverted = 0
    previous = None
    import numpy as np
    for k in range(1, len(rows)):
        frame = os.path.join(frames, f"frame_{k:05d}.ply")
        pos, faces = read_ply_positions(frame)
        now = area_vectors(pos, faces)
        if previous is not None:
            inverted += int(((now * previous).sum(axis=1) <= 0).sum())
        previous = now
    r = {
        "mesh": name, "flow": flow, "tau": tau, "steps": steps, "exit": p.returncode,
        "done": len(rows) - 1, "rises": rises, "inverted": inverted,
        "w0": w[0] if w else float("nan"), "w1": w[-1] if w else float("nan"),
        "e0": energy[0] if energy else float("nan"), "e1": energy[-1] if energy else float("nan"),
        "a0": angle[0] if angle else float("nan"), "a1": angle[-1] if angle else float("nan"),
        "amin": min(angle) if angle else float("nan"),
        "dv": (volume[-1] - volume[0]) / volume[0] if len(volume) > 1 else None,
        "seconds": seconds, "message": p.stderr.strip().splitlines()[-1] if p.returncode else "",
    }
    out_ply = os.path.join(work, tag + ".ply")
    r["fw0"] = start_willmore(quadfit, mesh_path, name, work)
    r["fw1"] = fresh_willmore(quadfit, out_ply, work) if os.path.exists(out_ply) else float("nan")
    checks = [r["exit"] == 0, rises == 0, inverted == 0, r["a1"] >= 0.8 * r["a0"]]
    if flow != "mcf" and name not in FLAT:
        checks.append(r["w1"] <= 0.7 * r["w0"])
    if flow != "mcf" and flow != "surface-diffusion" and name not in FLAT:
        # The curvature flows' column is their own E_h: W of a fresh corrected fit must fall too.
        checks.append(r["fw1"] <= 0.7 * r["fw0"])
    if flow == "surface-diffusion" and r["dv"] is not None:
        checks.append(abs(r["dv"]) < 5e-3)
    r["pass"] = all(checks)
    return r


def bench_arguments(report, flows=False):
    """`--quadfit`, `--meshes` and `--out` (default: `report` beside this script), with
    `flows` also `--flows`, and the repository's root."""
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(os.path.dirname(here))
    ap = argparse.ArgumentParser()
    ap.add_argument("--quadfit", default=os.path.join(root, "target/release/quadfit"))
    ap.add_argument("--meshes", default=os.path.join(root, "../shared/data/meshes"))
    ap.add_argument("--out", default=os.path.join(here, report))
    if flows:
        ap.add_argument("--flows", default=None,
                        help="comma-separated flows to run (default: every row)")
    return ap.parse_args(), root


def main():
    args, root = bench_arguments("RESULTS.md", flows=True)
    runs = [r for r in RUNS if args.flows is None or r[0] in args.flows.split(",")]
    results = []
    with tempfile.TemporaryDirectory() as work:
        for flow, tau, steps in runs:
            for name in MESHES:
                r = run(args.quadfit, os.path.join(args.meshes, name + ".obj"), name, flow, tau,
                        steps, work)
                results.append(r)
                print(f"{name:10s} {flow:17s} τ̂={tau:5s} {steps:3d} steps: "
                      f"{'PASS' if r['pass'] else 'FAIL'} exit {r['exit']} done {r['done']} "
                      f"E {r['e0']:.5g}->{r['e1']:.5g} W {r['w0']:.4g}->{r['w1']:.4g} "
                      f"fresh W {r['fw0']:.4g}->{r['fw1']:.4g} "
                      f"angle {r['a0']:.2f}->{r['a1']:.2f} (min {r['amin']:.2f}) "
                      f"rises {r['rises']} inverted {r['inverted']} "
                      f"{'' if r['dv'] is None else 'ΔV %.3f%% ' % (100 * r['dv'])}"
                      f"{r['seconds']:.1f}s {r['message'][:120]}", flush=True)
    commit = subprocess.run(["git", "-C", root, "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    with open(args.out, "w") as f:
        f.write("# Flows on the shared meshes\n\n")
        f.write(f"`python3 bench/flows/shared_meshes.py` at commit {commit}, "
                f"{datetime.date.today()}; method in the script's docstring.\n\n")
        f.write("| flow | τ̂ | steps | mesh | pass | exit | steps done | W before → after | "
                "fresh corrected W before → after | energy before → after | min angle before → after (lowest) | ΔV | s |\n")
        f.write("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
        for r in results:
            dv = "" if r["dv"] is None else f"{100 * r['dv']:+.3f}%"
            f.write(f"| {r['flow']} | {r['tau']} | {r['steps']} | {r['mesh']} | "
                    f"{'yes' if r['pass'] else '**no**'} | {r['exit']} | {r['done']} | "
                    f"{r['w0']:.4g} → {r['w1']:.4g} | {r['fw0']:.4g} → {r['fw1']:.4g} | "
                    f"{r['e0']:.5g} → {r['e1']:.5g} | "
                    f"{r['a0']:.2f}° → {r['a1']:.2f}° ({r['amin']:.2f}°) | {dv} | "
                    f"{r['seconds']:.1f} |\n")
        f.write("\n")
        for flow, tau, steps in runs:
            rs = [r for r in results if (r["flow"], r["tau"], r["steps"]) == (flow, tau, steps)]
            f.write(f"- {flow}, τ̂ = {tau}, {steps} steps: completes on "
                    f"{sum(r['exit'] == 0 and r['done'] == steps for r in rs)} of 8, passes every "
                    f"check on {sum(r['pass'] for r in rs)} of 8\n")
    print("wrote", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
