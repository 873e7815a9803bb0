#!/usr/bin/env bash
# Rate control and allocation benchmarks (bench/rate_control.py; BENCHMARKS.md
# "Rate control" and "Model-based allocation against the best uniform step"):
#
#   bench/rate_control.sh sweep    --bpvf 0.5..8 and --kg 0.05..2, four sequences, both profiles:
#                                  achieved against target (bench/results/rate_control.csv)
#   bench/rate_control.sh uniform  at 1, 2, 4 bpvf: KG error of the allocation against the best
#                                  single uniform step at equal rate
#                                  (bench/results/uniform_vs_allocation.csv)
#   bench/rate_control.sh all      both
#
# Options (after the mode): --sequences a,b --profiles default,paper (sweep) --rates 1,2,4
# --configs default,paper,paper:sequence (uniform: PROFILE[:RATE_PLAN] of the allocations)
# --md BENCHMARKS.md (replace its rate / uniform sections) --no-build. Sequences are folders
# of ../shared/data (NAME/NAME.pc2 + NAME/NAME.obj; MESHSEQ_DATA_DIR points elsewhere).
# Long (sweep about 15 min, uniform about 20 min on 2 cores): run it niced.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${MESHSEQ_BUILD_DIR:-build}
args=()
do_build=1
for a in "$@"; do
  if [ "$a" = --no-build ]; then do_build=0; else args+=("$a"); fi
done
if [ "$do_build" = 1 ]; then
  scripts/build.sh >/dev/null
fi
exec python3 bench/rate_control.py --build "$build" "${args[@]}"
