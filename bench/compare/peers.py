#!/usr/bin/env python3
"""Peer measurements of the quadfit comparison: libigl (Python bindings), CHOLMOD
(scikit-sparse) and SciPy CG, on the meshes written by `compare_quadfit generate`.

    python peers.py measure DIR/NAME METHOD [--reps K] [--limit SECONDS] [--cg-rtol R]

Loads NAME.V.npy (N x 3 float64), NAME.F.npy (M x 3 int) and NAME.exact.npy (N x 4: exact H, K,
k1, k2 in quadfit's convention: outward normals, H = (k1 + k2)/2, unit sphere H = -1), runs METHOD
once as a warm-up and then K times (default 5) and prints one JSON line (same fields as the Rust
side: warmup_s, times_s, median_s, rss_after_load_bytes, peak_rss_bytes, accuracy ...).

Methods (the timed region is exactly the call(s) named):

  cotmatrix            igl.cotmatrix(V, F).  Accuracy (untimed): cotangent mean curvature
                       H = sign(n . HN) |HN| / 2, HN = M^-1 L V, M = igl.massmatrix(VORONOI),
                       n = area-weighted vertex normal (outward), so a sphere gives H ~ -1/r as in
                       quadfit.
  massmatrix           igl.massmatrix(V, F, MASSMATRIX_TYPE_VORONOI).
  gaussian_curvature   igl.gaussian_curvature(V, F) (the angle deficit).  Accuracy (untimed):
                       K = deficit / mixed Voronoi area (diagonal of the VORONOI mass matrix).
  principal_curvature  igl.principal_curvature(V, F, radius=2, useKring=True).  libigl's values
                       are positive on a sphere with outward normals, the opposite of quadfit's
                       convention, so H = -(PV1 + PV2) / 2 and K = PV1 * PV2 (sign-free); |H| is
                       reported too.  If the warm-up run takes longer than --limit (default 60 s)
                       the method is reported as skipped.
  mcf_cholmod          one implicit cotangent mean curvature flow step (M - tau L) X' = M X,
                       tau = 1e-3 (the same tau as quadfit's (I - tau Delta) x' = x): cotmatrix and
                       massmatrix on the current positions, the numeric Cholesky factorization of
                       M - tau L with CHOLMOD reusing a symbolic analysis done once at set-up
                       (Factor.cholesky_inplace), and the solve of the three right-hand sides.
                       The steps are consecutive (warm-up = step 1, timed = steps 2, 3, ...).
  mcf_cg               the same step with scipy.sparse.linalg.cg per coordinate, no
                       preconditioner, started from the current positions X, relative residual
                       --cg-rtol (default 1e-10, quadfit's BiCGStab tolerance).

The timed region of the two MCF steps includes the rebuild of L and M (quadfit's step includes
its operator refresh); the JSON splits it into assemble / factor / solve seconds.
"""

import argparse
import json
import os
import resource
import statistics
import sys
import time

try:
    import numpy as np
except ImportError as _e:  # reported as a skipped job by measure()
    np = None
    NUMPY_ERROR = str(_e)

TAU = 1e-3
PEER_TOOL = {"mcf_cholmod": "cholmod", "mcf_cg": "scipy"}


def peak_rss_bytes():
    """Peak resident memory of this process (ru_maxrss is in KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def errors(a, b):
    e = np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))
    return {"max": float(e.max()), "rms": float(np.sqrt(np.mean(e * e)))}


def loaded_blas():
    """Shared libraries with 'blas' in their name mapped into this process."""
    libs = set()
    try:
        with open("/proc/self/maps") as f:
            for line in f:
                path = line.split()[-1]
                if "blas" in os.path.basename(path).lower():
                    libs.add(path)
    except OSError:
        pass
    return sorted(libs)


def time_runs(reps, fn):
    """Runs fn once as a warm-up and then reps times; the whole call is timed."""
    def once():
        t = time.perf_counter()
        fn()
        return time.perf_counter() - t
    warmup = once()
    return warmup, [once() for _ in range(reps)]


def time_self(reps, fn):
    """Like time_runs, but fn returns the seconds of its own timed region (bookkeeping such as
    residual checks stays outside)."""
    warmup = fn()
    return warmup, [fn() for _ in range(reps)]


def emit(record):
    print(json.dumps(record), flush=True)


def measure(stem, method, reps, limit, cg_rtol):
    name = os.path.basename(stem)
    if np is None:
        emit({"tool": PEER_TOOL.get(method, "libigl"), "mesh": name, "vertices": None, "method": method,
              "skipped": True, "reason": f"numpy not importable: {NUMPY_ERROR}"})
        return
    V = np.ascontiguousarray(np.load(stem + ".V.npy"), dtype=np.float64)
    F = np.ascontiguousarray(np.load(stem + ".F.npy"), dtype=np.int64)
    exact = np.load(stem + ".exact.npy")
    n = V.shape[0]
    base = {
        "tool": PEER_TOOL.get(method, "libigl"),
        "mesh": name,
        "vertices": n,
        "method": method,
    }
    try:
        import igl
    except ImportError as e:
        emit({**base, "skipped": True, "reason": f"libigl not importable: {e}"})
        return
    rss_loaded = peak_rss_bytes()
    voronoi = igl.MASSMATRIX_TYPE_VORONOI
    record = {}

    if method == "cotmatrix":
        warmup, times = time_runs(reps, lambda: igl.cotmatrix(V, F))
        L = igl.cotmatrix(V, F)
        M = igl.massmatrix(V, F, voronoi)
        N = igl.per_vertex_normals(V, F, igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_AREA)
        HN = (L @ V) / M.diagonal()[:, None]
        H = np.sign(np.einsum("ij,ij->i", HN, N)) * np.linalg.norm(HN, axis=1) / 2
        record["accuracy"] = {"H": errors(H, exact[:, 0]), "absH": errors(np.abs(H), np.abs(exact[:, 0]))}
        record["accuracy_of"] = "cotangent H (M^-1 L V, VORONOI mass, area-weighted normal for the sign)"
    elif method == "massmatrix":
        warmup, times = time_runs(reps, lambda: igl.massmatrix(V, F, voronoi))
    elif method == "gaussian_curvature":
        warmup, times = time_runs(reps, lambda: igl.gaussian_curvature(V, F))
        K = igl.gaussian_curvature(V, F) / igl.massmatrix(V, F, voronoi).diagonal()
        record["accuracy"] = {"K": errors(K, exact[:, 1])}
        record["accuracy_of"] = "angle-deficit K / mixed Voronoi area"
    elif method == "principal_curvature":
        t = time.perf_counter()
        out = igl.principal_curvature(V, F, 2, True)
        warmup = time.perf_counter() - t
        if warmup > limit:
            emit({**base, "skipped": True, "single_run_s": warmup,
                  "reason": f"one run took {warmup:.1f} s > {limit:g} s"})
            return
        times = []
        for _ in range(reps):
            t = time.perf_counter()
            out = igl.principal_curvature(V, F, 2, True)
            times.append(time.perf_counter() - t)
        _, _, pv1, pv2, bad = out
        H = -(pv1 + pv2) / 2
        K = pv1 * pv2
        record["accuracy"] = {
            "H": errors(H, exact[:, 0]),
            "absH": errors(np.abs(H), np.abs(exact[:, 0])),
            "K": errors(K, exact[:, 1]),
        }
        record["accuracy_of"] = "principal_curvature radius 2: H = -(PV1+PV2)/2 (sign flipped to quadfit's), K = PV1*PV2"
        record["bad_vertices"] = len(bad)
        record["radius"] = 2
    elif method in ("mcf_cholmod", "mcf_cg"):
        import scipy
        import scipy.sparse.linalg as sla
        state = {"X": V.copy()}
        parts = {"assemble_s": [], "factor_s": [], "solve_s": [], "residual": [], "iterations": []}

        def system(X):
            L = igl.cotmatrix(X, F)
            M = igl.massmatrix(X, F, voronoi)
            return (M - TAU * L).tocsc(), M

        if method == "mcf_cholmod":
            try:
                from sksparse.cholmod import analyze
                import sksparse
            except ImportError as e:
                emit({**base, "skipped": True, "reason": f"scikit-sparse not importable: {e}"})
                return
            A0, _ = system(V)
            factor = analyze(A0)  # symbolic analysis once (set-up, not timed)
            del A0
            record["versions"] = {"scikit-sparse": getattr(sksparse, "__version__", "?")}

            def step():
                t0 = time.perf_counter()
                A, M = system(state["X"])
                t1 = time.perf_counter()
                factor.cholesky_inplace(A)
                t2 = time.perf_counter()
                B = M @ state["X"]
                X = factor(B)
                t3 = time.perf_counter()
                parts["assemble_s"].append(t1 - t0)
                parts["factor_s"].append(t2 - t1)
                parts["solve_s"].append(t3 - t2)
                r = np.linalg.norm(A @ X - B, axis=0) / np.linalg.norm(B, axis=0)
                parts["residual"].append(float(r.max()))
                state["X"] = np.ascontiguousarray(X)
                return t3 - t0
        else:
            def step():
                t0 = time.perf_counter()
                A, M = system(state["X"])
                t1 = time.perf_counter()
                B = M @ state["X"]
                X = np.empty_like(B)
                its = []
                for c in range(3):
                    count = [0]

                    def cb(_xk, count=count):
                        count[0] += 1

                    X[:, c], info = sla.cg(A, B[:, c], x0=state["X"][:, c], rtol=cg_rtol,
                                           maxiter=100000, callback=cb)
                    if info != 0:
                        raise RuntimeError(f"cg did not converge (info {info})")
                    its.append(count[0])
                t2 = time.perf_counter()
                parts["assemble_s"].append(t1 - t0)
                parts["solve_s"].append(t2 - t1)
                parts["iterations"].append(its)
                r = np.linalg.norm(A @ X - B, axis=0) / np.linalg.norm(B, axis=0)
                parts["residual"].append(float(r.max()))
                state["X"] = X
                return t2 - t0
            record["cg_rtol"] = cg_rtol
            record["preconditioner"] = "none"
            parts.pop("factor_s")

        warmup, times = time_self(reps, step)
        record["tau"] = TAU
        record["breakdown_warmup_first"] = {k: v for k, v in parts.items() if v}
        record["blas_libraries"] = loaded_blas()
        record["scipy"] = scipy.__version__
    else:
        raise SystemExit(f"unknown method {method!r}")

    emit({
        **base,
        "warmup_s": warmup,
        "times_s": times,
        "median_s": statistics.median(times),
        "rss_after_load_bytes": rss_loaded,
        "peak_rss_bytes": peak_rss_bytes(),
        **record,
    })


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    m = sub.add_parser("measure")
    m.add_argument("stem", help="DIR/NAME of the mesh files")
    m.add_argument("method")
    m.add_argument("--reps", type=int, default=5)
    m.add_argument("--limit", type=float, default=60.0, help="skip principal_curvature above this many seconds per run")
    m.add_argument("--cg-rtol", type=float, default=1e-10)
    a = p.parse_args()
    measure(a.stem, a.method, a.reps, a.limit, a.cg_rtol)


if __name__ == "__main__":
    sys.exit(main())
