#!/usr/bin/env bash
# Side-by-side benchmark of quadfit against libigl (Python), CHOLMOD (scikit-sparse) and SciPy CG.
#
#   bench/compare/run.sh [--quick] [--willmore-655k] [--rounds R] [--reps K] [--reference-blas]
#
# Default (full) run: icospheres of levels 5, 7, 8 (10 242 / 163 842 / 655 362 vertices), a
# jittered torus (161 312) and a valence-irregular sphere (163 842); Willmore steps up to 200k
# vertices (--willmore-655k adds the 655k one: ~75 s and 12 GB per step); for the accuracy table
# only (curvature and assembly passes, no flow steps), a jittered ellipsoid and random-point
# sphere and ellipsoid (163 842 each). quadfit's curvature pass runs with the paper, adaptive,
# cubic and corrected schemes, assemble_scalar with adaptive, cubic and corrected, and the
# `quadfit curvature` command with its default (corrected) and with --scheme adaptive. Needs the
# two cores quiet. --quick: only
# 10k-vertex meshes (icosphere 5, small jittered torus, irregular sphere, jittered ellipsoid,
# random-point sphere and ellipsoid), about two to three minutes, to check the pipeline.
#
# Steps: Python venv in bench/compare/.venv with the pinned packages of requirements.txt
# (scikit-sparse needs libsuitesparse-dev: installed with apt-get when missing and running as
# root); an optimized BLAS for CHOLMOD (Debian's libopenblas0-pthread, downloaded with
# `apt-get download` and unpacked into the venv, used by the peer processes only through
# LD_LIBRARY_PATH; --reference-blas keeps the system BLAS); `cargo build --release --example
# compare_quadfit`; mesh generation into bench/compare/data/MODE; driver.py (quadfit and peer jobs
# interleaved, each a fresh process: one warm-up, then timed runs; medians over R rounds x K
# repetitions, default 5 x 1) writing bench/compare/results/MODE.jsonl; report.py writing
# bench/compare/RESULTS.md and bench/compare/times.svg.
#
# Environment variables are passed through unchanged (OPENBLAS_CORETYPE, OPENBLAS_L2_SIZE,
# RAYON_NUM_THREADS, ...); the report records the OPENBLAS_* ones.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
MODE=full
ROUNDS=5
REPS=1
DRIVER_ARGS=()
REFERENCE_BLAS=0
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) MODE=quick ;;
    --willmore-655k) DRIVER_ARGS+=(--willmore-655k) ;;
    --rounds) ROUNDS="$2"; shift ;;
    --reps) REPS="$2"; shift ;;
    --reference-blas) REFERENCE_BLAS=1 ;;
    -h|--help) sed -n '2,26p' "$0"; exit 0 ;;
    *) echo "run.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done

log() { echo "== $*" >&2; }
START=$(date +%s)

# --- Python venv and pinned packages -----------------------------------------------------------
VENV="$HERE/.venv"
PY=""
if [ ! -x "$VENV/bin/python" ]; then
  log "creating $VENV"
  python3 -m venv "$VENV" || echo "run.sh: could not create a venv; peer rows will be skipped" >&2
fi
if [ -x "$VENV/bin/python" ]; then
  PY="$VENV/bin/python"
  "$PY" -m pip install -q --disable-pip-version-check --upgrade pip >/dev/null 2>&1 || true
  INSTALL_LOG="$HERE/.venv/install.log"
  : >"$INSTALL_LOG"
  while read -r req; do
    case "$req" in ''|'#'*) continue ;; esac
    name="${req%%==*}"
    if [ "$name" = scikit-sparse ] && [ ! -f /usr/include/suitesparse/cholmod.h ]; then
      if [ "$(id -u)" = 0 ]; then
        log "installing libsuitesparse-dev (needed to build scikit-sparse)"
        (apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y libsuitesparse-dev) \
          >>"$INSTALL_LOG" 2>&1 || echo "run.sh: apt-get install libsuitesparse-dev failed" >&2
      else
        echo "run.sh: libsuitesparse-dev is missing and we are not root; skipping $req" >&2
        continue
      fi
    fi
    if "$PY" -m pip install -q --disable-pip-version-check "$req" >>"$INSTALL_LOG" 2>&1; then
      log "installed $req"
    else
      echo "run.sh: pip install $req FAILED (see $INSTALL_LOG); its rows will be marked skipped" >&2
    fi
  done <"$HERE/requirements.txt"
fi

# --- optimized BLAS for CHOLMOD (peer processes only) -------------------------------------------
PEER_LD=""
if [ "$REFERENCE_BLAS" = 0 ] && [ -n "$PY" ]; then
  OB="$VENV/openblas"
  OBLIB="$OB/usr/lib/x86_64-linux-gnu/openblas-pthread"
  if [ ! -f "$OBLIB/libblas.so.3" ] && command -v apt-get >/dev/null; then
    log "fetching Debian's libopenblas0-pthread for CHOLMOD (unpacked into $OB, not installed)"
    mkdir -p "$OB"
    ( cd "$OB" && rm -f ./*.deb && apt-get download libopenblas0-pthread >>"$VENV/install.log" 2>&1 \
      && dpkg -x libopenblas0-pthread_*.deb . ) \
      || echo "run.sh: could not fetch libopenblas0-pthread; CHOLMOD uses the system BLAS" >&2
  fi
  [ -f "$OBLIB/libblas.so.3" ] && PEER_LD="$OBLIB"
fi

# --- quadfit -------------------------------------------------------------------------------------
log "building the quadfit example (release)"
(cd "$ROOT" && cargo build --release --example compare_quadfit -p quadfit && cargo build --release -p quadfit-cli)
QF="$ROOT/target/release/examples/compare_quadfit"

DATA="$HERE/data/$MODE"
log "generating meshes into $DATA"
rm -rf "$DATA"
GEN_ARGS=()
[ "$MODE" = quick ] && GEN_ARGS+=(--quick)
"$QF" generate "$DATA" "${GEN_ARGS[@]}"
# The random-point meshes need SciPy (ConvexHull): written by meshes.py into the same directory;
# check-exact then compares every mesh's stored exact curvatures with quadfit's own surfaces.
if [ -n "$PY" ] && "$PY" -c "import scipy.spatial" 2>/dev/null; then
  "$PY" "$HERE/meshes.py" random "$DATA" "${GEN_ARGS[@]}"
else
  echo "run.sh: no SciPy in the venv; the random-point meshes are skipped" >&2
fi
"$QF" check-exact "$DATA"

# --- measurements ----------------------------------------------------------------------------------
mkdir -p "$HERE/results"
OUT="$HERE/results/$MODE.jsonl"
RUNPY="${PY:-python3}"
log "measuring ($MODE: $ROUNDS rounds x $REPS reps, quadfit and peers interleaved) -> $OUT"
"$RUNPY" "$HERE/driver.py" --data "$DATA" --quadfit "$QF" --python "$RUNPY" --out "$OUT" \
  --rounds "$ROUNDS" --reps "$REPS" --peer-ld-library-path "$PEER_LD" "${DRIVER_ARGS[@]}"

# --- report ----------------------------------------------------------------------------------------
log "writing the report"
"$RUNPY" "$HERE/report.py" --results "$OUT" --mode "$MODE" --root "$ROOT" \
  --python "$RUNPY" --peer-ld-library-path "$PEER_LD" \
  --markdown "$HERE/RESULTS.md" --plot "$HERE/times.svg"
log "done in $(( $(date +%s) - START )) s: $HERE/RESULTS.md"
