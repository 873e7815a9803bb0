#!/usr/bin/env bash
# ctest rd_benchmark_smoke: the benchmark command end to end on a tiny
# generated sequence (256 vertices, 20 frames) with the reduced sweep, into a
# temporary folder. Asserts that the CSV has rows for every coder and that the
# summary and the plot were written. gltfpack is the one optional coder: it is
# skipped (and the skip is printed) only when node/npm are missing.
set -euo pipefail
src=$1
build=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$build/bench/rd/rd_baselines" sample -o "$tmp/tube.glb" --around 16 --along 16 --frames 20
MESHSEQ_BUILD_DIR=$build "$src/scripts/rd_benchmark.sh" --no-build --quick --strict \
  --out "$tmp/out" --md "$tmp/summary.md" --work "$tmp/work" "$tmp/tube.glb"
csv=$tmp/out/rd_points.csv
fail() { echo "rd_smoke_test: $*" >&2; exit 1; }
[ -s "$csv" ] || fail "no CSV"
coders="meshseq-paper-gof32-n4 meshseq-paper-gof32-n1 meshseq-paper-gof32-nocomp meshseq-paper-whole-n4 meshseq-default meshseq-default-lifting meshseq-gltf-basis tg pca draco xz zstd"
if command -v node >/dev/null && command -v npm >/dev/null; then
  coders="$coders gltfpack"
else
  echo "rd_smoke_test: node/npm not found: gltfpack (optional) not checked"
fi
for c in $coders; do
  n=$(awk -F, -v c="$c" 'NR > 1 && $4 == c' "$csv" | wc -l)
  [ "$n" -ge 1 ] || fail "no row for coder $c"
  # Lossy coders: two points each, with a positive rate and a finite error.
  awk -F, -v c="$c" 'NR > 1 && $4 == c && !($8 > 0) { exit 1 }' "$csv" || fail "$c: bad bpvf"
done
# Lossless coders decode exactly; lossy ones have an error below 100 %.
awk -F, 'NR > 1 && ($4 == "xz" || $4 == "zstd") && $10 != 0 { exit 1 }' "$csv" || fail "lossless not exact"
awk -F, 'NR > 1 && !($10 >= 0 && $10 < 100) { exit 1 }' "$csv" || fail "KG error out of range"
[ -s "$tmp/out/rd_tube.png" ] || fail "no plot"
grep -q '<!-- rd:begin -->' "$tmp/summary.md" || fail "no summary section"
grep -q '### tube (256 vertices, 20 frames)' "$tmp/summary.md" || fail "summary lacks the sequence table"
grep -q '| TG static per frame |' "$tmp/summary.md" || fail "summary lacks the TG row"
echo "rd_smoke_test: $(($(wc -l < "$csv") - 1)) points, summary and plot written"
