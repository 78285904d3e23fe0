#!/usr/bin/env bash
# Runs fuzz targets one after the other (one libFuzzer process at a time), each for
# RUNS executions or SECONDS seconds, whichever comes first, with the seed corpus
# (./seed_corpus.sh) as starting point. Logs go to fuzz/logs/<target>.log.
#   fuzz/run_all.sh                  # every target
#   fuzz/run_all.sh read_ply validate
#   RUNS=100000 SECONDS_PER_TARGET=60 fuzz/run_all.sh
set -euo pipefail
cd "$(dirname "$0")"
[ -d corpus ] || ./seed_corpus.sh
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(read_obj read_ply read_off read_stl read_any validate)
mkdir -p logs
status=0
for t in "${targets[@]}"; do
    echo "== $t"
    if ! RUSTC_BOOTSTRAP=1 cargo fuzz run "$t" "corpus/$t" -- \
        -runs="${RUNS:-1000000}" -max_total_time="${SECONDS_PER_TARGET:-600}" \
        -max_len=65536 -print_final_stats=1 >"logs/$t.log" 2>&1; then
        echo "$t: CRASH, see fuzz/logs/$t.log and fuzz/artifacts/$t/"
        status=1
    fi
    grep -E '^#[0-9]+ +DONE|^Done [0-9]+ runs' "logs/$t.log" || tail -n 20 "logs/$t.log"
done
exit $status
