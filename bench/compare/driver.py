#!/usr/bin/env python3
"""Runs the quadfit and peer measurements of the comparison, interleaved, one process each.

    python driver.py --data DIR --quadfit BIN --out results.jsonl [--rounds R] [--reps K]
                     [--willmore-655k] [--only-mesh NAME ...]

For every mesh of DIR/meshes.json (smallest first) and every round 1..R, the quadfit jobs and the
peer jobs are run alternately (quadfit, peer, quadfit, peer, ...), so that slow drift of the
machine affects both sides alike.  Each job is a fresh process that loads the mesh, runs its
method once as a warm-up and then K times (`--reps`, default 1); the report takes the median
over all R x K timed runs (default 5 x 1).  The peak resident memory of every job is also read
by this driver from os.wait4 (ru_maxrss of the child), the same way for both sides.

quadfit jobs: assemble_scalar (Delta + Box), assemble (Delta, Box, grad, diamond), curvature
(compute_stencils), the same two passes with RAYON_NUM_THREADS=1, the curvature pass with the
paper, cubic and corrected schemes and assemble_scalar with the cubic and corrected schemes
(`--scheme`; the others use the library default, adaptive), mcf_lu, mcf_bicgstab, and willmore_lu (only up to 200k vertices unless
--willmore-655k; one 655k step takes ~75 s and 12 GB), mcf_energy and willmore_energy, and the
whole `quadfit` command as a user runs it on the mesh's PLY: cli_curvature (PLY out; with the
command's default scheme and with `--scheme adaptive`), cli_curvature_csv and cli_info (compare_quadfit.rs, `measure_cli`).  Peer jobs: cotmatrix, massmatrix,
gaussian_curvature, principal_curvature, mcf_cholmod, mcf_cg (see peers.py).  Meshes whose
meshes.json entry has "jobs": "accuracy" (the families added for the accuracy table: jittered
ellipsoid, random-point sphere and ellipsoid) get only the ACCURACY_QUADFIT_JOBS and
ACCURACY_PEER_JOBS (curvature and assembly passes; no flow steps, no 1-thread rows).  A peer
job that reports itself skipped (missing package, or principal_curvature slower than the limit)
is not run again for that mesh or larger ones; a job
that fails (non-zero exit, e.g. BiCGStab not converging) is not repeated in the later rounds of
the same mesh (the failures are deterministic).
"""

import argparse
import itertools
import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))

# (method, extra environment, fitting scheme; None = the default, adaptive)
QUADFIT_JOBS = [
    ("connectivity", {}, None),
    ("assemble_scalar", {}, None),
    ("assemble_scalar", {}, "cubic"),
    ("assemble_scalar", {}, "corrected"),
    ("assemble", {}, None),
    ("curvature", {}, None),
    ("curvature", {}, "cubic"),
    ("curvature", {}, "corrected"),
    ("curvature", {}, "paper"),
    ("assemble_scalar", {"RAYON_NUM_THREADS": "1"}, None),
    ("curvature", {"RAYON_NUM_THREADS": "1"}, None),
    ("mcf_lu", {}, None),
    ("mcf_bicgstab", {}, None),
    ("willmore_lu", {}, None),
    ("mcf_energy", {}, None),
    ("willmore_energy", {}, None),
    ("cli_curvature", {}, None),
    ("cli_curvature", {}, "adaptive"),
    ("cli_curvature_csv", {}, None),
    ("cli_info", {}, None),
]
PEER_JOBS = ["cotmatrix", "massmatrix", "gaussian_curvature", "principal_curvature",
             "mcf_cholmod", "mcf_cg"]
ACCURACY_QUADFIT_JOBS = {"connectivity", "assemble_scalar", "curvature"}
ACCURACY_PEER_JOBS = ["cotmatrix", "gaussian_curvature", "principal_curvature"]
PEER_TOOL = {"mcf_cholmod": "cholmod", "mcf_cg": "scipy"}
WILLMORE_DEFAULT_MAX_VERTICES = 200_000


def run(cmd, env, timeout):
    """Runs cmd, returns (returncode, stdout, stderr, child max RSS in bytes, wall seconds)."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=out, stderr=err, env=env)
        deadline = start + timeout
        while True:
            pid, status, usage = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            if time.perf_counter() > deadline:
                p.kill()  # this job only, by its pid
                pid, status, usage = os.wait4(p.pid, 0)
                break
            time.sleep(0.05)
        p.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - start
        out.seek(0)
        err.seek(0)
        return (p.returncode, out.read().decode(errors="replace"),
                err.read().decode(errors="replace"), usage.ru_maxrss * 1024, wall)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True)
    ap.add_argument("--quadfit", required=True, help="the compare_quadfit binary")
    ap.add_argument("--python", default=sys.executable)
    ap.add_argument("--out", required=True)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--reps", type=int, default=1)
    ap.add_argument("--willmore-655k", action="store_true")
    ap.add_argument("--limit", type=float, default=60.0, help="principal_curvature time limit per run (s)")
    ap.add_argument("--timeout", type=float, default=3600.0, help="per-job timeout (s)")
    ap.add_argument("--only-mesh", action="append", default=[], metavar="NAME",
                    help="measure only this mesh of meshes.json (repeatable)")
    ap.add_argument("--peer-ld-library-path", default="",
                    help="LD_LIBRARY_PATH for the peer jobs (e.g. an optimized BLAS for CHOLMOD)")
    a = ap.parse_args()

    with open(os.path.join(a.data, "meshes.json")) as f:
        meshes = sorted(json.load(f), key=lambda m: m["vertices"])
    if a.only_mesh:
        meshes = [m for m in meshes if m["name"] in a.only_mesh]
    skipped_peers = {}  # method -> reason, carried to larger meshes
    base_env = dict(os.environ)
    peer_env = dict(base_env)
    if a.peer_ld_library_path:
        peer_env["LD_LIBRARY_PATH"] = ":".join(
            p for p in [a.peer_ld_library_path, base_env.get("LD_LIBRARY_PATH", "")] if p)
    t0 = time.perf_counter()
    with open(a.out, "w") as out:
        def record(rec):
            out.write(json.dumps(rec) + "\n")
            out.flush()

        root = os.path.dirname(os.path.dirname(HERE))
        git = lambda *c: subprocess.run(["git", *c], cwd=root, capture_output=True, text=True).stdout.strip()
        record({"meta": "start", "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                "commit": git("rev-parse", "HEAD"),
                "dirty": bool(git("status", "--porcelain", "--untracked-files=no")),
                "loadavg": os.getloadavg(), "rounds": a.rounds, "reps": a.reps,
                "willmore_655k": a.willmore_655k, "limit_s": a.limit,
                "peer_ld_library_path": a.peer_ld_library_path,
                "meshes": meshes})

        for mesh in meshes:
            stem = os.path.join(a.data, mesh["name"])
            n = mesh["vertices"]
            accuracy_only = mesh.get("jobs") == "accuracy"
            qjobs = [(m, e, s) for (m, e, s) in QUADFIT_JOBS
                     if m != "willmore_lu" or n <= WILLMORE_DEFAULT_MAX_VERTICES or a.willmore_655k]
            if accuracy_only:
                qjobs = [(m, e, s) for (m, e, s) in qjobs if m in ACCURACY_QUADFIT_JOBS and not e]
            peer_jobs = ACCURACY_PEER_JOBS if accuracy_only else PEER_JOBS
            failed = set()  # jobs that failed on this mesh: deterministic, not repeated
            for rnd in range(1, a.rounds + 1):
                pjobs = [m for m in peer_jobs if m not in skipped_peers and m not in failed]
                for q, p in itertools.zip_longest(
                        [q for q in qjobs if job_id(q) not in failed], pjobs):
                    if q is not None:
                        method, extra, scheme = q
                        env = {**base_env, **extra}
                        cmd = [a.quadfit, "measure", stem, method, "--reps", str(a.reps)]
                        if scheme:
                            cmd += ["--scheme", scheme]
                        rec = job(record, cmd, env, a.timeout, "quadfit", mesh, method, rnd, extra,
                                  scheme)
                        if rec.get("error"):
                            failed.add(job_id(q))
                    if p is not None and p not in skipped_peers:
                        cmd = [a.python, os.path.join(HERE, "peers.py"), "measure", stem, p,
                               "--reps", str(a.reps), "--limit", str(a.limit)]
                        rec = job(record, cmd, peer_env, a.timeout, "peer", mesh, p, rnd, {})
                        if rec.get("skipped"):
                            skipped_peers[p] = rec.get("reason", "skipped")
                            print(f"  {p}: skipped from here on ({skipped_peers[p]})", file=sys.stderr)
                        elif rec.get("error"):
                            failed.add(p)
            print(f"[{time.perf_counter() - t0:7.1f} s] {mesh['name']} done", file=sys.stderr)
        record({"meta": "end", "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                "loadavg": os.getloadavg(), "total_s": time.perf_counter() - t0,
                "skipped_peers": skipped_peers})
    print(f"total {time.perf_counter() - t0:.1f} s", file=sys.stderr)


def job_id(q):
    method, extra, scheme = q
    return (method + (f" --scheme {scheme}" if scheme else "")
            + "".join(f" {k}={v}" for k, v in sorted(extra.items())))


def job(record, cmd, env, timeout, side, mesh, method, rnd, extra, scheme=None):
    rc, stdout, stderr, maxrss, wall = run(cmd, env, timeout)
    lines = [l for l in stdout.splitlines() if l.startswith("{")]
    if rc == 0 and lines:
        rec = json.loads(lines[-1])
    else:
        tool = "quadfit" if side == "quadfit" else PEER_TOOL.get(method, "libigl")
        rec = {"tool": tool, "mesh": mesh["name"],
               "vertices": mesh["vertices"], "method": method, "error": True,
               "returncode": rc, "stderr_tail": stderr[-2000:]}
        if scheme:
            rec["scheme"] = scheme
    rec["mesh"] = mesh["name"]
    rec["vertices"] = mesh["vertices"]
    rec["round"] = rnd
    rec["child_maxrss_bytes"] = maxrss
    rec["job_wall_s"] = wall
    if extra:
        rec["env"] = extra
    record(rec)
    status = ("skipped" if rec.get("skipped") else "ERROR" if rec.get("error")
              else f"median {rec.get('median_s', float('nan')):.4g} s")
    threads = f" ({extra['RAYON_NUM_THREADS']} thread)" if "RAYON_NUM_THREADS" in extra else ""
    threads += f" [{scheme}]" if scheme else ""
    print(f"  r{rnd} {mesh['name']:>20} {rec['tool']:>8} {method}{threads}: {status}, "
          f"max RSS {maxrss / 2**20:.0f} MiB, job {wall:.1f} s", file=sys.stderr, flush=True)
    return rec


if __name__ == "__main__":
    main()
