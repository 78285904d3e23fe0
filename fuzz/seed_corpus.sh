#!/usr/bin/env bash
# Copies the seed corpora from tests/data/ into fuzz/corpus/<target>/ (which is not committed:
# libFuzzer adds to it while it runs). Run from anywhere; safe to re-run.
set -euo pipefail
cd "$(dirname "$0")"
data=../tests/data
for fmt in obj ply off stl; do
    mkdir -p "corpus/read_$fmt"
    # Files of the format, plus garbage and the empty file: every reader must refuse those.
    cp $data/*."$fmt" $data/bad/*."$fmt" $data/topology/*."$fmt" corpus/read_$fmt/ 2>/dev/null || true
    cp $data/bad/garbage.bin $data/bad/empty.obj "corpus/read_$fmt/"
done
mkdir -p corpus/read_any
cp $data/*.obj $data/*.ply $data/bad/* $data/topology/*.obj corpus/read_any/
rm -f corpus/read_any/README.md
python3 make_seeds.py corpus
for d in corpus/*/; do echo "$d: $(ls "$d" | wc -l) files, $(du -sh "$d" | cut -f1)"; done
