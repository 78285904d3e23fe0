#!/usr/bin/env python3
"""Writes RESULTS.md and the time-per-vertex plot from the JSON lines of driver.py.

    python report.py --results results/MODE.jsonl --mode quick|full --root REPO
                     --markdown RESULTS.md --plot times.svg [--python PY]

Standard library only, except the plot (matplotlib; skipped with a note when missing).
Medians are over all timed runs of all rounds; peak RSS is the largest ru_maxrss the driver saw
for the job's processes (os.wait4), which includes the interpreter / binary, the loaded mesh and
any set-up of that job.
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
from collections import defaultdict

QUADFIT_LABELS = {
    "assemble_scalar": "Δ+□ assembly (assemble_scalar)",
    "assemble": "Δ, □, ∇, ◇ assembly (assemble)",
    "curvature": "curvature pass (compute_curvatures)",
    "connectivity": "connectivity (Connectivity::build)",
    "mcf_lu": "MCF step, LU",
    "mcf_bicgstab": "MCF step, BiCGStab-ILU(1)",
    "willmore_lu": "Willmore step, LU",
    "mcf_energy": "MCF energy step (default)",
    "willmore_energy": "Willmore energy step (default)",
    "cli_curvature": "`curvature M.ply -o C.ply`, whole process",
    "cli_curvature_csv": "`curvature M.ply -o C.csv --format csv`, whole process",
    "cli_info": "`info M.ply`, whole process",
}
PEER_LABELS = {
    "cotmatrix": "libigl cotmatrix",
    "massmatrix": "libigl massmatrix (Voronoi)",
    "gaussian_curvature": "libigl gaussian_curvature",
    "principal_curvature": "libigl principal_curvature (radius 2)",
    "mcf_cholmod": "cotangent MCF step, CHOLMOD",
    "mcf_cg": "cotangent MCF step, SciPy CG",
}


def sh(cmd, cwd=None):
    try:
        return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=60).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "?"


def mem_gib():
    try:
        with open("/proc/meminfo") as f:
            kb = int(f.readline().split()[1])
        return f"{kb / 2**20:.1f}"
    except (OSError, ValueError, IndexError):
        return "?"


# Fitting schemes other than the default (adaptive) get their own keys, "METHOD@SCHEME".
# ("adaptive" only where given explicitly: the `cli_curvature` job run with `--scheme adaptive`.)
SCHEMES = ("cubic", "paper", "corrected", "adaptive")
# Families whose cubic H and K RMS must be <= 0.5 x libigl principal_curvature r2 at the finest
# level (issue 12); every other family <= 1.0 x.
HALF_FAMILIES = ("torus_jitter", "ellipsoid_jitter", "random_ellipsoid")
# The scheme the README recommends for meshes of unknown quality (issue 12): <= 0.5 x libigl
# principal_curvature r2 on every family except these, where <= 1.0 x.
RECOMMENDED = "corrected"
RECOMMENDED_ONE_FAMILIES = ("random_sphere", "sphere_jitter")
FAMILY_TEXT = {
    "icosphere": "icosphere",
    "torus_jitter": "jittered torus",
    "irregular": "valence-irregular sphere",
    "ellipsoid_jitter": "jittered ellipsoid",
    "random_sphere": "random-point sphere",
    "random_ellipsoid": "random-point ellipsoid",
}


def key_of(rec):
    """(tool, method label key) of a record; quadfit single-thread runs and schemes other than
    the default get their own keys."""
    method = rec["method"]
    scheme = rec.get("scheme")
    # The library jobs record "adaptive" when run with the default; only the command's runs
    # with an explicit `--scheme adaptive` are a scheme of their own.
    explicit = scheme != "adaptive" or method.startswith("cli_")
    if rec["tool"] == "quadfit" and scheme in SCHEMES and explicit:
        method += "@" + scheme
    if rec["tool"] == "quadfit" and rec.get("env", {}).get("RAYON_NUM_THREADS") == "1":
        method += "@1t"
    return rec["tool"], method


def label(tool, method):
    if tool == "quadfit":
        parts = method.split("@")
        text = "quadfit " + QUADFIT_LABELS.get(parts[0], parts[0])
        for p in parts[1:]:
            text += ", 1 thread" if p == "1t" else f", {p} scheme"
        return text
    return PEER_LABELS.get(method, f"{tool} {method}")


def family_of(mesh):
    """The family of a meshes.json entry (older results have none: derived from the name)."""
    if mesh.get("family"):
        return mesh["family"]
    name = mesh["name"].removesuffix("_small")
    return name.rstrip("0123456789")


class Results:
    def __init__(self, path):
        self.meta = {}
        self.recs = defaultdict(list)  # (mesh, tool, method) -> records
        self.meshes = []
        with open(path) as f:
            for line in f:
                rec = json.loads(line)
                if "meta" in rec:
                    self.meta[rec["meta"]] = rec
                    continue
                tool, method = key_of(rec)
                self.recs[(rec["mesh"], tool, method)].append(rec)
        self.meshes = sorted(self.meta.get("start", {}).get("meshes", []), key=lambda m: m["vertices"])
        if not self.meshes:
            seen = {}
            for (mesh, _, _), rs in self.recs.items():
                seen[mesh] = {"name": mesh, "vertices": rs[0]["vertices"]}
            self.meshes = sorted(seen.values(), key=lambda m: m["vertices"])

    def methods(self):
        """(tool, method) keys present, quadfit first, in the label tables' order."""
        present = {(t, m) for (_, t, m) in self.recs}
        order = [("quadfit", m + s) for m in QUADFIT_LABELS
                 for s in ("", *(f"@{x}" for x in SCHEMES), "@1t")]
        order += [(t, m) for m in PEER_LABELS for t in ("libigl", "cholmod", "scipy")]
        return [k for k in order if k in present]

    def get(self, mesh, tool, method):
        return self.recs.get((mesh, tool, method), [])

    def status(self, mesh, tool, method):
        rs = self.get(mesh, tool, method)
        if not rs:
            return "not run"
        if any(r.get("skipped") for r in rs):
            r = next(r for r in rs if r.get("skipped"))
            return "skipped: " + r.get("reason", "")
        if all(r.get("error") for r in rs):
            err = rs[0].get("stderr_tail", "")
            if "NotConverged" in err:
                return "did not converge"
            if rs[0].get("returncode", 0) < 0:
                return f"killed (signal {-rs[0]['returncode']})"
            return "failed"
        return None

    def times(self, mesh, tool, method):
        return [t for r in self.get(mesh, tool, method) if not r.get("error") and not r.get("skipped")
                for t in r.get("times_s", [])]

    def median(self, mesh, tool, method):
        ts = self.times(mesh, tool, method)
        return statistics.median(ts) if ts else None

    def peak_rss(self, mesh, tool, method):
        vals = [r.get("child_maxrss_bytes") or r.get("peak_rss_bytes") for r in self.get(mesh, tool, method)
                if not r.get("error") and not r.get("skipped")]
        vals = [v for v in vals if v]
        return max(vals) if vals else None

    def load_rss(self, mesh, tool, method):
        vals = [r.get("rss_after_load_bytes") for r in self.get(mesh, tool, method)
                if r.get("rss_after_load_bytes")]
        return min(vals) if vals else None

    def first(self, mesh, tool, method, field):
        for r in self.get(mesh, tool, method):
            if field in r:
                return r[field]
        return None


def fmt_s(x):
    if x is None:
        return "—"
    if x >= 100:
        return f"{x:.0f}"
    if x >= 1:
        return f"{x:.2f}"
    if x >= 0.01:
        return f"{x:.3f}"
    return f"{x:.2e}"


def fmt_mib(b):
    return "—" if not b else f"{b / 2**20:.0f}"


def fmt_e(x):
    return "—" if x is None else f"{x:.2e}"


def ratio(a, b):
    return None if a is None or b is None or b == 0 else a / b


def fmt_r(x):
    return "—" if x is None else f"{x:.3g}"


def environment(args, res):
    lines = []
    pins = []
    req = os.path.join(os.path.dirname(os.path.abspath(__file__)), "requirements.txt")
    with open(req) as f:
        pins = [l.split("==")[0].strip().lower() for l in f if l.strip() and not l.startswith("#")]
    freeze = sh([args.python, "-m", "pip", "freeze"]) if args.python else ""
    installed = {l.split("==")[0].lower(): l for l in freeze.splitlines() if "==" in l}
    start, end = res.meta.get("start", {}), res.meta.get("end", {})
    # The commit the measurements ran at (recorded by driver.py), else the current one.
    commit = start.get("commit") or sh(["git", "rev-parse", "HEAD"], cwd=args.root)
    dirty = start.get("dirty") if "dirty" in start else \
        sh(["git", "status", "--porcelain", "--untracked-files=no"], cwd=args.root)
    lines.append(f"- run: `{args.mode}`; started {start.get('time', '?')}, "
                 f"{(end.get('total_s') or 0) / 60:.1f} min of measurements; "
                 f"{start.get('rounds', '?')} rounds × {start.get('reps', '?')} timed run(s) per job, one "
                 f"warm-up run per job process; quadfit and peer jobs alternate")
    lines.append(f"- load average at start / end: {start.get('loadavg', '?')} / {end.get('loadavg', '?')}")
    lines.append(f"- CPU: {cpu_model()}; `nproc` = {sh(['nproc']) or os.cpu_count()}; "
                 f"memory {mem_gib()} GiB")
    lines.append(f"- OS: {platform.platform()}")
    lines.append(f"- quadfit commit `{commit or '?'}`{' (with uncommitted changes)' if dirty else ''}; "
                 f"{sh(['rustc', '-V'])}; release profile of the workspace")
    lines.append(f"- Python {sh([args.python, '-c', 'import platform; print(platform.python_version())'])}; "
                 "pinned packages (`pip freeze`): "
                 + ", ".join(f"`{installed[p]}`" if p in installed else f"**{p}: not installed**" for p in pins))
    env_blas = {k: v for k, v in os.environ.items() if k.startswith("OPENBLAS")}
    lines.append("- environment: " + (", ".join(f"`{k}={v}`" for k, v in sorted(env_blas.items()))
                                       or "no `OPENBLAS_*` variables set")
                 + f"; `RAYON_NUM_THREADS` {os.environ.get('RAYON_NUM_THREADS', 'unset')} "
                   "(quadfit uses all hardware threads except in the rows marked “1 thread”)")
    blas = None
    for m in res.meshes:
        blas = res.first(m["name"], "cholmod", "mcf_cholmod", "blas_libraries")
        if blas:
            break
    if blas:
        sys_blas = [b for b in blas if "site-packages" not in b]
        root = os.path.abspath(args.root) + os.sep
        sys_blas = [b[len(root):] if b.startswith(root) else b for b in sys_blas]
        lines.append(f"- BLAS loaded by CHOLMOD's process (besides the numpy/scipy wheels' own): "
                     f"{', '.join('`' + b + '`' for b in sys_blas) or '?'}"
                     + (" (Debian's OpenBLAS unpacked by run.sh)" if any("openblas" in b for b in sys_blas) else ""))
    return lines


def timing_tables(res):
    out = []
    methods = res.methods()
    header = "| method | " + " | ".join(f"{m['name']} ({m['vertices']:,})" for m in res.meshes) + " |"
    sep = "|---|" + "---:|" * len(res.meshes)
    out += ["Median seconds (µs per vertex in parentheses):", "", header, sep]
    for tool, method in methods:
        cells = []
        for m in res.meshes:
            st = res.status(m["name"], tool, method)
            med = res.median(m["name"], tool, method)
            if med is not None:
                cells.append(f"{fmt_s(med)} ({med * 1e6 / m['vertices']:.3g})")
            else:
                cells.append(st if st else "—")
        out.append(f"| {label(tool, method)} | " + " | ".join(cells) + " |")
    out += ["", "Peak resident memory of the job's process, MiB (after loading the mesh, in parentheses; "
            "quadfit's binary with a loaded mesh is a few MiB, a Python process with numpy, scipy and igl "
            "imported ~60 MiB):", "", header, sep]
    for tool, method in methods:
        cells = []
        for m in res.meshes:
            p = res.peak_rss(m["name"], tool, method)
            l = res.load_rss(m["name"], tool, method)
            cells.append("—" if p is None else f"{fmt_mib(p)} ({fmt_mib(l)})")
        out.append(f"| {label(tool, method)} | " + " | ".join(cells) + " |")
    return out


def spread_table(res):
    out = ["Run-to-run spread, max/min of the timed runs (above ~1.3: noisy, e.g. a busy machine):", "",
           "| method | " + " | ".join(m["name"] for m in res.meshes) + " |",
           "|---|" + "---:|" * len(res.meshes)]
    for tool, method in res.methods():
        cells = []
        for m in res.meshes:
            ts = res.times(m["name"], tool, method)
            cells.append(f"{max(ts) / min(ts):.2f} (n={len(ts)})" if ts and min(ts) > 0 else "—")
        out.append(f"| {label(tool, method)} | " + " | ".join(cells) + " |")
    return out


def med(res, mesh, tool, method):
    return res.median(mesh, tool, method)


def ratio_tables(res):
    rows = [
        ("Δ+□ assembly / cotmatrix", [("quadfit", "assemble_scalar")], [("libigl", "cotmatrix")]),
        ("(connectivity + Δ+□ assembly, which includes the curvature pass) / cotmatrix",
         [("quadfit", "connectivity"), ("quadfit", "assemble_scalar")], [("libigl", "cotmatrix")]),
        ("(connectivity + curvature pass) / principal_curvature",
         [("quadfit", "connectivity"), ("quadfit", "curvature")], [("libigl", "principal_curvature")]),
        ("Δ+□ assembly + a second, separate curvature pass / cotmatrix",
         [("quadfit", "assemble_scalar"), ("quadfit", "curvature")],
         [("libigl", "cotmatrix")]),
        ("Δ+□ assembly / (cotmatrix + massmatrix)", [("quadfit", "assemble_scalar")],
         [("libigl", "cotmatrix"), ("libigl", "massmatrix")]),
        ("Δ+□ assembly, 1 thread / cotmatrix", [("quadfit", "assemble_scalar@1t")], [("libigl", "cotmatrix")]),
        ("curvature pass / principal_curvature", [("quadfit", "curvature")], [("libigl", "principal_curvature")]),
        ("cubic curvature pass / adaptive curvature pass", [("quadfit", "curvature@cubic")],
         [("quadfit", "curvature")]),
        ("cubic Δ+□ assembly / adaptive Δ+□ assembly", [("quadfit", "assemble_scalar@cubic")],
         [("quadfit", "assemble_scalar")]),
        ("(connectivity + cubic curvature pass) / principal_curvature",
         [("quadfit", "connectivity"), ("quadfit", "curvature@cubic")], [("libigl", "principal_curvature")]),
        ("corrected curvature pass / adaptive curvature pass", [("quadfit", "curvature@corrected")],
         [("quadfit", "curvature")]),
        ("corrected Δ+□ assembly / adaptive Δ+□ assembly", [("quadfit", "assemble_scalar@corrected")],
         [("quadfit", "assemble_scalar")]),
        ("(connectivity + corrected curvature pass) / principal_curvature",
         [("quadfit", "connectivity"), ("quadfit", "curvature@corrected")], [("libigl", "principal_curvature")]),
        ("cubic curvature pass / principal_curvature", [("quadfit", "curvature@cubic")],
         [("libigl", "principal_curvature")]),
        ("curvature pass, 1 thread / principal_curvature", [("quadfit", "curvature@1t")],
         [("libigl", "principal_curvature")]),
        ("curvature pass / (cotmatrix + massmatrix + gaussian_curvature)", [("quadfit", "curvature")],
         [("libigl", "cotmatrix"), ("libigl", "massmatrix"), ("libigl", "gaussian_curvature")]),
        ("MCF energy step / CHOLMOD step", [("quadfit", "mcf_energy")], [("cholmod", "mcf_cholmod")]),
        ("MCF step BiCGStab / CHOLMOD step", [("quadfit", "mcf_bicgstab")], [("cholmod", "mcf_cholmod")]),
        ("MCF step LU / CHOLMOD step", [("quadfit", "mcf_lu")], [("cholmod", "mcf_cholmod")]),
        ("MCF step BiCGStab / SciPy CG step", [("quadfit", "mcf_bicgstab")], [("scipy", "mcf_cg")]),
        ("MCF step LU / SciPy CG step", [("quadfit", "mcf_lu")], [("scipy", "mcf_cg")]),
    ]
    out = ["Ratios quadfit / peer of the median times (below 1: quadfit faster):", "",
           "| ratio | " + " | ".join(f"{m['name']}" for m in res.meshes) + " |",
           "|---|" + "---:|" * len(res.meshes)]
    for name, num, den in rows:
        cells = []
        for m in res.meshes:
            a = [med(res, m["name"], t, k) for t, k in num]
            b = [med(res, m["name"], t, k) for t, k in den]
            cells.append(fmt_r(ratio(None if None in a else sum(a), None if None in b else sum(b))))
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    return out


def accuracy_tables(res):
    out = ["Errors against the exact curvature of the smooth surface at the vertices (max / RMS). "
           "Sign convention: quadfit's (outward normal, unit sphere H = −1); libigl's "
           "principal_curvature values are positive on a sphere and were negated for H "
           "(K = PV1·PV2 needs no flip); |H| is convention-free.", "",
           "| mesh | method | H max | H RMS | abs H max | abs H RMS | K max | K RMS |",
           "|---|---|---:|---:|---:|---:|---:|---:|"]
    sources = [("quadfit", "curvature@paper", "quadfit curvature pass, paper scheme"),
               ("quadfit", "curvature", "quadfit curvature pass, adaptive scheme (default)"),
               ("quadfit", "curvature@cubic", "quadfit curvature pass, cubic scheme"),
               ("quadfit", "curvature@corrected", "quadfit curvature pass, corrected scheme"),
               ("libigl", "cotmatrix", "cotangent H (M⁻¹LV, Voronoi mass)"),
               ("libigl", "gaussian_curvature", "angle-deficit K / mixed area"),
               ("libigl", "principal_curvature", "libigl principal_curvature radius 2")]
    for m in res.meshes:
        for tool, method, text in sources:
            acc = res.first(m["name"], tool, method, "accuracy")
            if not acc:
                st = res.status(m["name"], tool, method)
                if st:
                    out.append(f"| {m['name']} | {text} | {st} | | | | | |")
                continue
            g = lambda q, f: fmt_e(acc.get(q, {}).get(f))
            out.append(f"| {m['name']} | {text} | {g('H', 'max')} | {g('H', 'rms')} | {g('absH', 'max')} | "
                       f"{g('absH', 'rms')} | {g('K', 'max')} | {g('K', 'rms')} |")
    out += ["", "RMS errors of quadfit's schemes relative to libigl principal_curvature radius 2 on the same "
            "mesh (below 1: quadfit more accurate):", "",
            "| mesh | H: paper | H: adaptive | H: cubic | H: corrected | K: paper | K: adaptive | K: cubic "
            "| K: corrected |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for m in res.meshes:
        pa = res.first(m["name"], "libigl", "principal_curvature", "accuracy")
        if not pa:
            continue
        cells = []
        for q in ("H", "K"):
            for method in ("curvature@paper", "curvature", "curvature@cubic", "curvature@corrected"):
                qa = res.first(m["name"], "quadfit", method, "accuracy") or {}
                cells.append(fmt_r(ratio(qa.get(q, {}).get("rms"), pa.get(q, {}).get("rms"))))
        out.append(f"| {m['name']} | " + " | ".join(cells) + " |")
    return out


def solver_details(res):
    out = ["| mesh | step | iterations (warm-up first) | max relative residual | breakdown (median s) |",
           "|---|---|---|---:|---|"]
    for m in res.meshes:
        name = m["name"]
        for tool, method in (("quadfit", "mcf_lu"), ("quadfit", "mcf_bicgstab"), ("quadfit", "willmore_lu"),
                             ("quadfit", "mcf_energy"), ("quadfit", "willmore_energy"),
                             ("cholmod", "mcf_cholmod"), ("scipy", "mcf_cg")):
            rs = [r for r in res.get(name, tool, method) if not r.get("error") and not r.get("skipped")]
            if not rs:
                continue
            r = rs[0]
            if tool == "quadfit":
                its = r.get("iterations_warmup_first")
                resid = max(r.get("residuals_warmup_first") or [0])
                brk = f"set-up {fmt_s(statistics.median([x['setup_s'] for x in rs]))} (not timed)"
            else:
                b = r.get("breakdown_warmup_first", {})
                its = b.get("iterations", "—") if tool == "scipy" else "direct"
                resid = max(b.get("residual") or [0])
                parts = []
                for k in ("assemble_s", "factor_s", "solve_s"):
                    vals = [v for x in rs for v in x.get("breakdown_warmup_first", {}).get(k, [])[1:]]
                    if vals:
                        parts.append(f"{k[:-2]} {fmt_s(statistics.median(vals))}")
                brk = ", ".join(parts)
            out.append(f"| {name} | {label(tool, method)} | {its} | {resid:.1e} | {brk} |")
    return out


def targets(res):
    out = []
    icos = [m for m in res.meshes if m["name"].startswith("icosphere")]
    big = max(icos, key=lambda m: m["vertices"]) if icos else None
    tori = [m for m in res.meshes if m["name"].startswith("torus")]
    torus = max(tori, key=lambda m: m["vertices"]) if tori else None

    def where(m, want):
        return "" if m and m["name"] == want else \
            f" — *evaluated on {m['name']} ({m['vertices']:,} vertices), not {want}: not the target's size*" \
            if m else " — *mesh not measured*"

    def verdict(ok):
        return "n/a" if ok is None else ("**MET**" if ok else "**MISSED**")

    # 1
    if big:
        a = med(res, big["name"], "quadfit", "assemble_scalar")
        cn = med(res, big["name"], "quadfit", "connectivity")
        c = med(res, big["name"], "quadfit", "curvature")
        cot = med(res, big["name"], "libigl", "cotmatrix")
        both = None if None in (a, cn) else a + cn
        r = ratio(both, cot)
        r_sum = ratio(None if None in (both, c) else both + c, cot)
        out.append(f"1. Δ+□ assembly + curvature pass ≤ 1.0 × libigl cotmatrix (655k icosphere): "
                   f"{verdict(None if r is None else r <= 1.0)} — connectivity {fmt_s(cn)} s + "
                   f"`assemble_scalar` {fmt_s(a)} s (from V, F, as cotmatrix) vs cotmatrix {fmt_s(cot)} s, "
                   f"ratio {fmt_r(r)} (without the connectivity, which flows build once: "
                   f"{fmt_r(ratio(a, cot))}). `assemble_scalar` *is* the curvature pass too: its one sweep "
                   f"of per-vertex fits writes Δ and □ and every vertex's normal, H, K, k1, k2 "
                   f"(`Operators::stencils().vertices()`); running the curvature pass again separately "
                   f"({fmt_s(c)} s) would give ratio {fmt_r(r_sum)}{where(big, 'icosphere8')}")
    # 2
    if torus:
        c0 = med(res, torus["name"], "quadfit", "curvature")
        cn = med(res, torus["name"], "quadfit", "connectivity")
        c = None if None in (c0, cn) else c0 + cn
        pc = med(res, torus["name"], "libigl", "principal_curvature")
        qa = res.first(torus["name"], "quadfit", "curvature", "accuracy") or {}
        pa = res.first(torus["name"], "libigl", "principal_curvature", "accuracy") or {}
        speed = ratio(pc, c)
        try:
            acc_ok = qa["H"]["rms"] <= pa["H"]["rms"] and qa["K"]["rms"] <= pa["K"]["rms"]
            acc_text = (f"H RMS {qa['H']['rms']:.2e} vs {pa['H']['rms']:.2e}, "
                        f"K RMS {qa['K']['rms']:.2e} vs {pa['K']['rms']:.2e}")
        except KeyError:
            acc_ok, acc_text = None, "accuracy missing"
        ok = None if speed is None or acc_ok is None else (speed >= 10 and acc_ok)
        out.append(f"2. curvature pass ≥ 10× faster than principal_curvature (radius 2) with H and K RMS "
                   f"no worse (jittered torus): {verdict(ok)} — speed-up {fmt_r(speed)}× "
                   f"(connectivity + curvature pass {fmt_s(c)} s vs {fmt_s(pc)} s: {'met' if speed and speed >= 10 else 'missed'}); "
                   f"{acc_text} ({'met' if acc_ok else 'missed' if acc_ok is not None else 'n/a'})"
                   f"{where(torus, 'torus_jitter')}")
    # 3
    if big:
        q = med(res, big["name"], "quadfit", "mcf_bicgstab")
        ql = med(res, big["name"], "quadfit", "mcf_lu")
        ch = med(res, big["name"], "cholmod", "mcf_cholmod")
        cg = med(res, big["name"], "scipy", "mcf_cg")
        r1, r2 = ratio(q, ch), ratio(q, cg)
        ok = None if r1 is None or r2 is None else (r1 <= 0.3 and r2 <= 1.0)
        out.append(f"3. one MCF step ≤ 0.3 × CHOLMOD cotangent step and ≤ 1.0 × SciPy CG step (655k): "
                   f"{verdict(ok)} — quadfit BiCGStab (Solver::auto's choice above 200k unknowns) "
                   f"{fmt_s(q)} s vs CHOLMOD {fmt_s(ch)} s (ratio {fmt_r(r1)}, target ≤ 0.3) and CG {fmt_s(cg)} s "
                   f"(ratio {fmt_r(r2)}, target ≤ 1.0); quadfit LU {fmt_s(ql)} s (ratios {fmt_r(ratio(ql, ch))}, "
                   f"{fmt_r(ratio(ql, cg))}){where(big, 'icosphere8')}")
    # 3b, 5: the energy steps (issue 11, item 6)
    if big:
        qe = med(res, big["name"], "quadfit", "mcf_energy")
        ch = med(res, big["name"], "cholmod", "mcf_cholmod")
        r = ratio(qe, ch)
        out.append(f"3b. MCF energy step (the default of `fair`) ≤ 0.3 × CHOLMOD cotangent step (655k): "
                   f"{verdict(None if r is None else r <= 0.3)} — {fmt_s(qe)} s vs {fmt_s(ch)} s "
                   f"(ratio {fmt_r(r)}){where(big, 'icosphere8')}")
        we = med(res, big["name"], "quadfit", "willmore_energy")
        peak = res.peak_rss(big["name"], "quadfit", "willmore_energy")
        rss = None if not peak else peak / 1e9
        ok = None if we is None or not rss else (we <= 10 and rss <= 3)
        out.append(f"5. Willmore energy step ≤ 10 s and ≤ 3 GB (655k): {verdict(ok)} — {fmt_s(we)} s, "
                   f"peak {'n/a' if not rss else f'{rss:.2f} GB'}{where(big, 'icosphere8')}")
    # 4
    if len(icos) >= 2:
        parts, passes_ok = [], True
        for method in ("connectivity", "assemble_scalar", "assemble", "curvature", "mcf_bicgstab", "mcf_lu",
                       "willmore_lu", "mcf_energy", "willmore_energy"):
            per = [(m["vertices"], med(res, m["name"], "quadfit", method)) for m in icos]
            per = [(n, t / n) for n, t in per if t is not None]
            if len(per) < 2:
                continue
            vals = [p for _, p in per]
            spread = max(vals) / min(vals)
            if method in ("connectivity", "assemble_scalar", "assemble", "curvature"):
                passes_ok &= spread <= 1.5
            parts.append(f"{method} {spread:.2f}× ({', '.join(f'{p * 1e6:.3g}' for p in vals)} µs/vertex)")
        span = f"{icos[0]['vertices']:,} to {icos[-1]['vertices']:,} vertices"
        out.append(f"4. quadfit time per vertex within 1.5× from 10k to 655k vertices: {verdict(passes_ok)} for "
                   f"the assembly and curvature passes (max/min over {span}) — " + "; ".join(parts)
                   + ". The flow steps are listed for information (their cost per vertex grows with the "
                   "solver's work) and do not enter the verdict."
                   + ("" if icos[-1]["name"] == "icosphere8" else " *Not the target's range.*"))
    else:
        out.append("4. quadfit time per vertex within 1.5× from 10k to 655k vertices: n/a — only "
                   f"{len(icos)} icosphere size measured")
    out += cubic_cost_targets(res, icos, verdict)
    out += cubic_accuracy_targets(res, verdict)
    out += recommended_accuracy_targets(res, verdict)
    out += command_targets(res, big, verdict, where)
    return out


def command_targets(res, big, verdict, where):
    """Issue 14, items 1, 2 and 3: the whole `quadfit curvature` process at 655k <= 0.5x libigl
    cotmatrix in process, CSV output adding <= 0.15 s, and `quadfit info` <= the curvature
    command on the same mesh; item 2, `assemble_scalar` one-shot <= 0.35 s."""
    if not big:
        return []
    c = med(res, big["name"], "quadfit", "cli_curvature")
    ca = med(res, big["name"], "quadfit", "cli_curvature@adaptive")
    csv = med(res, big["name"], "quadfit", "cli_curvature_csv")
    info = med(res, big["name"], "quadfit", "cli_info")
    cot = med(res, big["name"], "libigl", "cotmatrix")
    peak = res.peak_rss(big["name"], "quadfit", "cli_curvature")
    r, ra = ratio(c, cot), ratio(ca, cot)
    extra = None if None in (c, csv) else csv - c
    per_vertex = "n/a" if not peak else f"{peak / big['vertices']:.0f} B/vertex"
    # `info` against the faster of the two curvature commands measured.
    fastest = min((t for t in (c, ca) if t is not None), default=None)
    # Item 2: the process's first call (thread-pool start, first touch of every array) is the
    # one-shot; the median of the later calls in the same process shows what is left of a
    # one-shot penalty.
    one_shot = res.first(big["name"], "quadfit", "assemble_scalar", "warmup_s")
    again = med(res, big["name"], "quadfit", "assemble_scalar")
    return [
        f"14-1. `quadfit curvature` whole process (read binary PLY, connectivity, fit, write PLY) "
        f"≤ 0.5 × libigl cotmatrix in process (655k): with its default scheme ({RECOMMENDED}) "
        f"{verdict(None if r is None else r <= 0.5)} — {fmt_s(c)} s vs {fmt_s(cot)} s (ratio {fmt_r(r)}; "
        f"peak RSS {per_vertex}); with `--scheme adaptive` {verdict(None if ra is None else ra <= 0.5)} — "
        f"{fmt_s(ca)} s (ratio {fmt_r(ra)}); CSV output adds {fmt_s(extra)} s (target ≤ 0.15 s: "
        f"{verdict(None if extra is None else extra <= 0.15)}){where(big, 'icosphere8')}",
        f"14-2. `assemble_scalar` one-shot at 655k ≤ 0.35 s (from V, F and the connectivity, "
        f"the library default, adaptive): {verdict(None if one_shot is None else one_shot <= 0.35)} — "
        f"{fmt_s(one_shot)} s, the process's first call; the later calls' median "
        f"{fmt_s(again)} s{where(big, 'icosphere8')}",
        f"14-3. `quadfit info` ≤ `quadfit curvature` on the same mesh (655k; the faster of the default "
        f"and `--scheme adaptive` commands): {verdict(None if None in (info, fastest) else info <= fastest)} — "
        f"{fmt_s(info)} s vs {fmt_s(fastest)} s{where(big, 'icosphere8')}",
    ]


def cubic_cost_targets(res, icos, verdict):
    """Issue 12, "Cost": the cubic curvature pass and assemble_scalar at most 3x the adaptive
    ones at 164k and 655k, and the cubic curvature pass still >= 5x faster than
    principal_curvature r2 in the same run."""
    wanted = ("icosphere7", "icosphere8")
    sized = [m for m in icos if m["name"] in wanted]
    note = ""
    if not sized and icos:
        sized = [max(icos, key=lambda m: m["vertices"])]
        note = (f" — *evaluated on {sized[0]['name']} ({sized[0]['vertices']:,} vertices), not the 164k and "
                "655k icospheres: not the target's sizes*")
    elif len(sized) < len(wanted):
        note = " — *" + ", ".join(w for w in wanted if w not in {m['name'] for m in sized}) + " not measured*"
    others = [m for m in res.meshes if m not in sized]

    def numbers(m):
        name = m["name"]
        c, cc = med(res, name, "quadfit", "curvature"), med(res, name, "quadfit", "curvature@cubic")
        a, ac = med(res, name, "quadfit", "assemble_scalar"), med(res, name, "quadfit", "assemble_scalar@cubic")
        cn = med(res, name, "quadfit", "connectivity")
        pc = med(res, name, "libigl", "principal_curvature")
        return {"rc": ratio(cc, c), "ra": ratio(ac, a), "c": c, "cc": cc, "a": a, "ac": ac, "cn": cn, "pc": pc,
                "speed": ratio(pc, None if None in (cn, cc) else cn + cc), "speed0": ratio(pc, cc)}

    def ok_all(vals, test):
        return None if not vals or None in vals else all(test(v) for v in vals)

    out = []
    nums = {m["name"]: numbers(m) for m in res.meshes}
    ok = ok_all([nums[m["name"]][k] for m in sized for k in ("rc", "ra")], lambda r: r <= 3.0)
    parts = [f"{m['name']}: curvature pass {fmt_s(nums[m['name']]['cc'])} s vs {fmt_s(nums[m['name']]['c'])} s "
             f"(ratio {fmt_r(nums[m['name']]['rc'])}), `assemble_scalar` {fmt_s(nums[m['name']]['ac'])} s vs "
             f"{fmt_s(nums[m['name']]['a'])} s (ratio {fmt_r(nums[m['name']]['ra'])})" for m in sized]
    info = [f"{m['name']} {fmt_r(nums[m['name']]['rc'])} / {fmt_r(nums[m['name']]['ra'])}" for m in others
            if nums[m["name"]]["rc"] is not None or nums[m["name"]]["ra"] is not None]
    out.append("6. cubic scheme at most 3× the adaptive scheme's time, curvature pass and `assemble_scalar` "
               f"(164k and 655k icospheres): {verdict(ok)} — " + "; ".join(parts or ["not measured"])
               + (". Other meshes, for information (curvature / assemble_scalar ratio): " + ", ".join(info)
                  if info else "") + note)
    ok = ok_all([nums[m["name"]]["speed"] for m in sized], lambda r: r >= 5.0)
    parts = [f"{m['name']}: {fmt_r(nums[m['name']]['speed'])}× (connectivity + cubic curvature pass "
             f"{fmt_s(None if None in (nums[m['name']]['cn'], nums[m['name']]['cc']) else nums[m['name']]['cn'] + nums[m['name']]['cc'])} s "
             f"vs {fmt_s(nums[m['name']]['pc'])} s; without the connectivity {fmt_r(nums[m['name']]['speed0'])}×)"
             for m in sized]
    info = [f"{m['name']} {fmt_r(nums[m['name']]['speed'])}×" for m in others if nums[m["name"]]["speed"] is not None]
    out.append("6b. cubic curvature pass ≥ 5× faster than principal_curvature (radius 2) in the same run "
               f"(164k and 655k icospheres, connectivity included as in target 2): {verdict(ok)} — "
               + "; ".join(parts or ["not measured"])
               + (". Other meshes, for information: " + ", ".join(info) if info else "") + note)
    return out


def cubic_accuracy_targets(res, verdict):
    """Issue 12, "Against libigl": at the finest level of every family, the cubic scheme's H and K
    RMS errors <= 0.5 x principal_curvature r2 on the jittered torus, jittered ellipsoid and
    random-point ellipsoid, <= 1.0 x on every other family."""
    return accuracy_targets(res, verdict, "curvature@cubic", "7", "cubic",
                            lambda fam: 0.5 if fam in HALF_FAMILIES else 1.0)


def recommended_accuracy_targets(res, verdict):
    """Issue 12, "Against libigl", second bullet: at the finest level of every family, the H and
    K RMS errors of the scheme the README recommends for meshes of unknown quality (RECOMMENDED)
    <= 0.5 x principal_curvature r2, except on the jittered and random-point spheres
    (RECOMMENDED_ONE_FAMILIES), where <= 1.0 x."""
    return accuracy_targets(res, verdict, f"curvature@{RECOMMENDED}", "8",
                            f"{RECOMMENDED} scheme (recommended for meshes of unknown quality)",
                            lambda fam: 1.0 if fam in RECOMMENDED_ONE_FAMILIES else 0.5)


def accuracy_targets(res, verdict, key, number, title, bound_of):
    """One target line per family: the H and K RMS errors of the quadfit method `key` at the
    family's finest level against principal_curvature r2, within `bound_of(family)` times."""
    out = []
    families = []
    for m in res.meshes:
        if family_of(m) not in families:
            families.append(family_of(m))
    for k, fam in enumerate(families):
        bound = bound_of(fam)
        have = [m for m in res.meshes if family_of(m) == fam
                and res.first(m["name"], "quadfit", key, "accuracy")
                and res.first(m["name"], "libigl", "principal_curvature", "accuracy")]
        head = (f"{number}{chr(ord('a') + k)}. {title} H and K RMS ≤ {bound:g} × principal_curvature r2, "
                f"{FAMILY_TEXT.get(fam, fam)}, finest level: ")
        if not have:
            out.append(head + "n/a — not measured")
            continue
        m = max(have, key=lambda m: m["vertices"])
        qa = res.first(m["name"], "quadfit", key, "accuracy")
        pa = res.first(m["name"], "libigl", "principal_curvature", "accuracy")
        try:
            rh, rk = qa["H"]["rms"] / pa["H"]["rms"], qa["K"]["rms"] / pa["K"]["rms"]
            ok = rh <= bound and rk <= bound
            text = (f"H RMS {qa['H']['rms']:.2e} vs {pa['H']['rms']:.2e} (ratio {rh:.3g}), "
                    f"K RMS {qa['K']['rms']:.2e} vs {pa['K']['rms']:.2e} (ratio {rk:.3g})")
        except (KeyError, TypeError, ZeroDivisionError):
            ok, text = None, "accuracy missing"
        note = "" if m["vertices"] >= 100_000 else \
            f" — *evaluated on {m['name']} ({m['vertices']:,} vertices): not the full run's finest level*"
        out.append(head + f"{verdict(ok)} — {m['name']}: {text}{note}")
    return out


def plot(res, path, mode):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        return f"(no plot: matplotlib not available: {e})"
    fig, ax = plt.subplots(figsize=(10, 6))
    colors = plt.get_cmap("tab20").colors
    markers = {"torus": "x", "irregular": "^", "ellipsoid_jitter": "s", "random_sphere": "d",
               "random_ellipsoid": "D"}
    for i, (tool, method) in enumerate(res.methods()):
        pts = [(m["vertices"], res.median(m["name"], tool, method), m["name"]) for m in res.meshes]
        pts = [(n, t / n * 1e6, name) for n, t, name in pts if t is not None]
        if not pts:
            continue
        color = colors[(2 * i) % 20 + (i // 10) % 2]
        style = "-" if tool == "quadfit" else "--"
        ico = [(n, t) for n, t, name in pts if name.startswith("icosphere")]
        ax.plot(*zip(*ico) if ico else ([], []), style, marker="o", color=color, label=label(tool, method))
        for prefix, marker in markers.items():
            other = [(n, t) for n, t, name in pts if name.startswith(prefix)]
            if other:
                ax.plot(*zip(*other), linestyle="none", marker=marker, color=color)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("vertices")
    ax.set_ylabel("median time per vertex (µs)")
    title = ("quadfit (solid) vs libigl / CHOLMOD / SciPy (dashed)\n"
             "icospheres (o, joined), jittered torus (x), valence-irregular sphere (^), jittered ellipsoid (s), "
             "random-point sphere (d) and ellipsoid (D)")
    if mode == "quick":
        title = "QUICK RUN (not the headline numbers)\n" + title
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(path)
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--results", required=True)
    ap.add_argument("--mode", default="full")
    ap.add_argument("--root", default=".")
    ap.add_argument("--python", default="python3")
    ap.add_argument("--peer-ld-library-path", default="")
    ap.add_argument("--markdown", required=True)
    ap.add_argument("--plot", required=True)
    a = ap.parse_args()
    res = Results(a.results)
    md = []
    if a.mode == "quick":
        md += ["# quadfit vs libigl / CHOLMOD — QUICK RUN (not the headline numbers)", "",
               "> **Quick run (`bench/compare/run.sh --quick`): 10k-vertex meshes only, taken to check the "
               "pipeline, possibly on a busy machine. These are not the headline numbers; the full run is "
               "`bench/compare/run.sh` on a quiet machine.** Targets that name 655k meshes are evaluated on the "
               "largest mesh present and say so.", ""]
    else:
        md += ["# quadfit vs libigl / CHOLMOD — full run", ""]
    load = (res.meta.get("start") or {}).get("loadavg") or [0.0]
    if load[0] > 0.5:
        md += [f"> **Warning: the machine was not quiet — 1-minute load average {load[0]:.2f} when the "
               "measurements started (another process was using a core). Times and ratios are unreliable; "
               "see the spread table.**", ""]
    md += ["Generated by `bench/compare/report.py` from `" + os.path.relpath(a.results, os.path.dirname(a.markdown))
           + "`. Method and caveats: `bench/compare/README.md`.", "", "## Machine and versions", ""]
    md += environment(a, res)
    md += ["", "## Meshes", "", "| name | vertices | description |", "|---|---:|---|"]
    for m in res.meshes:
        md.append(f"| {m['name']} | {m['vertices']:,} | {m.get('description', '')} |")
    md += ["", "## Targets", ""] + targets(res)
    md += ["", "## Times", ""] + timing_tables(res)
    md += [""] + spread_table(res)
    md += ["", "## Ratios", ""] + ratio_tables(res)
    md += ["", "## Accuracy", ""] + accuracy_tables(res)
    md += ["", "## Flow steps: solver details", ""] + solver_details(res)
    skipped = (res.meta.get("end") or {}).get("skipped_peers") or {}
    failed = sorted({f"{k[0]}: {label(k[1], k[2])} — " + " ".join(
        next(r for r in rs if r.get("error")).get("stderr_tail", "").split())[:300]
        for k, rs in res.recs.items() if any(r.get("error") for r in rs)})
    if skipped or failed:
        md += ["", "## Skipped and failed", ""]
        md += [f"- {m}: skipped ({why}) on this and larger meshes" for m, why in skipped.items()]
        md += [f"- {f}" for f in failed]
    note = plot(res, a.plot, a.mode)
    md += ["", "## Plot", "", note or f"![time per vertex]({os.path.basename(a.plot)})", ""]
    with open(a.markdown, "w") as f:
        f.write("\n".join(md))
    print("\n".join(md))


if __name__ == "__main__":
    main()
