#!/usr/bin/env python3
"""Cost of `quadfit.curvature` called from Python against the Rust curvature pass.

    python crates/python/bench/curvature_vs_rust.py [--level 8] [--reps 5] [--rounds 3] [--dir DIR]

Writes the unit icosphere of LEVEL (8: 655 362 vertices; tests/meshes.py) in the format of
the comparison harness (bench/compare: NAME.V.npy float64, NAME.F.npy int32, NAME.exact.npy),
then times, in ROUNDS alternating rounds of REPS runs each (every Rust round after its own
warm-up run), the medians over all runs:

* Python: `quadfit.curvature(V, F)` on those arrays — the whole call: checking and copying
  V and F, building the connectivity, the fits, and the result arrays;
* Rust: `compare_quadfit measure DIR/NAME connectivity` and `… curvature` (the same
  `Connectivity::build` and `compute_stencils_with` without the vector operators that
  `quadfit.curvature` runs), built here with `cargo build --release --example compare_quadfit`.

It prints the times and the ratio Python / (Rust connectivity + curvature pass), the issue's
target being at most 1.1 (and, for reference, Python / curvature pass alone). Run it on quiet
cores; both sides use rayon's default thread count.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import List

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
sys.path.insert(0, str(HERE.parent / "tests"))

import quadfit  # noqa: E402
from meshes import icosphere  # noqa: E402


def rust_times(tool: Path, stem: Path, method: str, reps: int) -> List[float]:
    """The timed runs (seconds) of one `compare_quadfit measure` process."""
    out = subprocess.run([str(tool), "measure", str(stem), method, "--reps", str(reps)],
                         check=True, capture_output=True, text=True).stdout
    return [float(t) for t in json.loads(out.strip().splitlines()[-1])["times_s"]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level", type=int, default=8)
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--dir", type=Path, default=None, help="where to write the mesh (default: a temporary directory)")
    args = parser.parse_args()

    subprocess.run(["cargo", "build", "--release", "--quiet", "--example", "compare_quadfit"],
                   cwd=REPO, check=True)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    tool = target / "release" / "examples" / "compare_quadfit"

    V, F = icosphere(args.level)
    F = F.astype(np.int32)
    with tempfile.TemporaryDirectory() as tmp:
        directory = args.dir or Path(tmp)
        directory.mkdir(parents=True, exist_ok=True)
        stem = directory / f"icosphere{args.level}"
        np.save(f"{stem}.V.npy", V)
        np.save(f"{stem}.F.npy", F)
        np.save(f"{stem}.exact.npy", np.tile([-1.0, 1.0, -1.0, -1.0], (len(V), 1)))

        quadfit.curvature(V, F)  # warm-up
        times: List[float] = []
        rust_conn: List[float] = []
        rust_curv: List[float] = []
        for _ in range(args.rounds):
            for _ in range(args.reps):
                start = time.perf_counter()
                c = quadfit.curvature(V, F)
                times.append(time.perf_counter() - start)
            rust_conn += rust_times(tool, stem, "connectivity", args.reps)
            rust_curv += rust_times(tool, stem, "curvature", args.reps)
        python = statistics.median(times)
        connectivity = statistics.median(rust_conn)
        curvature = statistics.median(rust_curv)

    rust = connectivity + curvature
    print(f"mesh: unit icosphere level {args.level}, {len(V)} vertices, {len(F)} faces")
    print(f"H RMS error: {np.sqrt(np.mean((c.H + 1.0) ** 2)):.3e}")
    def spread(ts: List[float]) -> str:
        return f"median {statistics.median(ts):.4f} s (min {min(ts):.4f}, max {max(ts):.4f}, {len(ts)} runs)"

    print(f"python quadfit.curvature: {spread(times)}")
    print(f"rust connectivity:        {spread(rust_conn)}")
    print(f"rust curvature pass:      {spread(rust_curv)}")
    print(f"ratio python / (connectivity + curvature pass): {python / rust:.3f}  (target <= 1.1)")
    print(f"ratio python / curvature pass alone:            {python / curvature:.3f}")


if __name__ == "__main__":
    main()
