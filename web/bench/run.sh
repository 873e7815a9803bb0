#!/usr/bin/env bash
# WASM decode throughput in Node and in headless Chromium next to native
# (BENCHMARKS.md, section WASM). One command, after scripts/build.sh:
#   web/bench/run.sh [RUNS]
# Encodes the real sequences at KG 0.2 % into build/web-bench/ (once), then
# prints two markdown tables, a row per sequence: the fastest of RUNS
# (default 7) full decodes of the file in memory (open + every GOF) for each
# engine; first on every core (native) and with the threaded WASM decoder
# (Node, and Chromium in the cross-origin isolated page of `meshseq view`),
# then on one core (native under taskset) and with the one-thread decoder.
# Node and Chromium time their runs after 3 s of untimed ones (their WASM
# code is optimized as it gets hot); the last column has their first run.
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-7}
build=${MESHSEQ_BUILD_DIR:-build}
bin=$build/tools/meshseq
data=${MESHSEQ_DATA_DIR:-../shared/data}
out=$build/web-bench
mkdir -p "$out"
export MESHSEQ_BINARY=$bin
# field KEY: that top-level field of the JSON object on stdin.
field() { node -e 'let s="";process.stdin.on("data",d=>s+=d).on("end",()=>console.log(JSON.parse(s)[process.argv[1]]))' "$1"; }
ms() { echo "$1" | field "${2:-seconds}" | awk '{printf "%.0f", $1 * 1000}'; }
first() { echo "$(ms "$1" first_seconds) / $(ms "$2" first_seconds)"; }
mv() { echo "$1" | field mvertices_per_second | awk '{printf "%.2f", $1}'; }
ratios() { awk -v n="$(mv "$1")" -v j="$(mv "$2")" -v c="$(mv "$3")" 'BEGIN{printf "%.2f / %.2f", j / n, c / n}'; }
one=()
echo "| sequence | frames x vertices | bytes | native ms | Node ms | Chromium ms | native / Node / Chromium M vertices/s | Node / Chromium against native | first run Node / Chromium ms |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for name in chicken cow horse-gallop samba; do
  src=$data/$name/$name
  [ -f "$src.pc2" ] || continue
  msq=$out/$name.msq
  [ -f "$msq" ] || "$bin" encode -i "$src.pc2" --mesh "$src.obj" -o "$msq" --kg 0.2 -y >/dev/null
  n=$("$build/web/msq_decode_bench" "$msq" "$runs")
  j=$(node web/bench/node_decode.mjs "$msq" "$runs")
  c=$(node web/bench/browser_decode.mjs "$msq" "$runs")
  info=$("$bin" info -i "$msq" --json)
  frames=$(echo "$info" | field frames)
  vertices=$(echo "$info" | field vertices)
  bytes=$(stat -c %s "$msq")
  echo "| $name | $frames x $vertices | $bytes | $(ms "$n") | $(ms "$j") | $(ms "$c") | $(mv "$n") / $(mv "$j") / $(mv "$c") | $(ratios "$n" "$j" "$c") | $(first "$j" "$c") |"
  n1=$(taskset -c 0 "$build/web/msq_decode_bench" "$msq" "$runs")
  j1=$(node web/bench/node_decode.mjs "$msq" "$runs" one)
  c1=$(node web/bench/browser_decode.mjs "$msq" "$runs" one)
  one+=("| $name | $(ms "$n1") | $(ms "$j1") | $(ms "$c1") | $(mv "$n1") / $(mv "$j1") / $(mv "$c1") | $(ratios "$n1" "$j1" "$c1") | $(first "$j1" "$c1") |")
done
echo
echo "One core (native under taskset -c 0) and the one-thread WASM decoder:"
echo
echo "| sequence | native ms | Node ms | Chromium ms | native / Node / Chromium M vertices/s | Node / Chromium against native | first run Node / Chromium ms |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
printf '%s\n' "${one[@]}"
