#!/usr/bin/env bash
# Regenerates the seed corpora fuzz/corpus/<target>/seed-* from small
# synthetic sequences and meshes (fuzz/make_corpus.cpp; nothing from
# ../shared/data). Builds fuzz_make_corpus in build/ (or $MESHSEQ_BUILD_DIR)
# first. Other files in fuzz/corpus/ (merged corpora) are kept.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${MESHSEQ_BUILD_DIR:-build}
[ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j 2 --target fuzz_make_corpus >/dev/null
find fuzz/corpus -name 'seed-*' -delete 2>/dev/null || true
"$build/fuzz/fuzz_make_corpus" fuzz/corpus
