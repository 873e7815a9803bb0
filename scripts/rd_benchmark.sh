#!/usr/bin/env bash
# Rate-distortion benchmark: every coder swept over its rate on the
# sequences of ../shared/data (or those given), CSV + plots in bench/results,
# summary between <!-- rd:begin --> and <!-- rd:end --> in BENCHMARKS.md.
#
#   scripts/rd_benchmark.sh [--quick] [--coders a,b] [--merge] [--out DIR] [--md FILE]
#                           [--work DIR] [--no-build] [INPUT[=MESH.obj] ...]
#
# Long: run it niced (`nice scripts/rd_benchmark.sh`); about 40 minutes for
# the four sequences on a 2-core machine. bench/rd/README.md describes the
# coders and what is counted. gltfpack is installed here with `npm ci` into
# bench/rd/node (pinned by its package-lock.json), never by the build.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${MESHSEQ_BUILD_DIR:-build}
args=()
do_build=1
for a in "$@"; do
  if [ "$a" = --no-build ]; then do_build=0; else args+=("$a"); fi
done
if [ "$do_build" = 1 ]; then
  scripts/build.sh
fi
export RD_BENCHMARK_COMMAND="scripts/rd_benchmark.sh${*:+ $*}"
exec python3 bench/rd/rd_benchmark.py --build "$build" "${args[@]}"
