#!/usr/bin/env bash
# Builds and runs the libFuzzer targets of fuzz/ (clang, ASan + UBSan).
#
#   scripts/fuzz.sh [--smoke] [--build-only] [--time SECONDS] [--jobs N] [TARGET...]
#
# Without --smoke: each target (all of them by default) fuzzes for --time
# seconds (default 600) in fuzz/corpus-work/TARGET (git-ignored; seeded from
# fuzz/corpus/TARGET and fuzz/regressions/TARGET), saving crashing inputs to
# fuzz/corpus-work/artifacts/TARGET/. --jobs N runs N targets at once
# (default 1; the machine is shared: every fuzzer runs under nice -n 19).
#
# --smoke (what scripts/test.sh runs): each target over its committed corpus
# and regressions, then mutating for --time seconds (default 5), writing
# nothing into the tree. The smoke run's mutations are seeded from the
# commit (MESHSEQ_FUZZ_SEED overrides): a failure that CI found replays on
# any machine at that commit, where a longer --time goes on from it.
#
# A target that fails prints what it wrote besides libFuzzer's progress
# lines (the sanitizer's report, an assertion or terminate message, the
# stack) and, up to 16 KB, the failing input in base64.
#
# Prints a table: target, executions, wall seconds, exec/s, new units, peak
# RSS, result, then "fuzz: N passed, M failed". Exits 1 if any target found
# a crash. Build: build-fuzz/
# (MESHSEQ_FUZZ_BUILD_DIR), RelWithDebInfo with assertions on (NDEBUG off,
# _GLIBCXX_ASSERTIONS). With MESHSEQ_FUZZ_WITH_TESTS=1 that build also holds
# the tool and the test suite (built with the same sanitizers: scripts/test.sh
# runs the suite there, then the smoke run, from one build); --build-only
# builds and stops.
set -euo pipefail
cd "$(dirname "$0")/.."

smoke=0
build_only=0
seconds=""
jobs=1
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --smoke) smoke=1 ;;
    --build-only) build_only=1 ;;
    --time) seconds=$2; shift ;;
    --jobs) jobs=$2; shift ;;
    -h|--help) sed -n '2,29p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1") ;;
  esac
  shift
done
all=(msq_decoder entropy connectivity pc2_reader mdd_reader obj_reader gltf_reader roundtrip c_api)
[ ${#targets[@]} -gt 0 ] || targets=("${all[@]}")
[ -n "$seconds" ] || { [ $smoke = 1 ] && seconds=5 || seconds=600; }

if ! command -v clang++ >/dev/null; then
  echo "fuzz.sh: clang++ not found (the fuzz targets need clang's libFuzzer)" >&2
  exit 1
fi
build=${MESHSEQ_FUZZ_BUILD_DIR:-build-fuzz}
with_tests=OFF
[ "${MESHSEQ_FUZZ_WITH_TESTS:-0}" = 1 ] && with_tests=ON
cmake -S . -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g -D_GLIBCXX_ASSERTIONS" -DMESHSEQ_FUZZ=ON \
  -DMESHSEQ_BUILD_TESTS=$with_tests -DMESHSEQ_BUILD_TOOLS=$with_tests -DMESHSEQ_BUILD_BENCH=OFF \
  -DMESHSEQ_BUILD_WASM=OFF >/dev/null
if [ $with_tests = ON ]; then
  nice -n 19 cmake --build "$build" -j "$(nproc)"
else
  nice -n 19 cmake --build "$build" -j 2 --target $(printf 'fuzz_%s ' "${targets[@]}") >/dev/null
fi
[ $build_only = 0 ] || exit 0

# Per target: the largest single allocation a correct run can make (the
# decoder targets use DecodeOptions scaled down, see msq_decoder_target.cpp;
# every count is checked against those or against the input size before it
# is allocated), the input size, and the time one input may take.
malloc_mb() {
  case "$1" in
    roundtrip) echo 256 ;;
    gltf_reader) echo 256 ;;
    *) echo 128 ;;
  esac
}
max_len() {
  case "$1" in
    msq_decoder|gltf_reader|obj_reader) echo 16384 ;;
    roundtrip) echo 6144 ;;
    *) echo 8192 ;;
  esac
}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}

work=fuzz/corpus-work
seed=${MESHSEQ_FUZZ_SEED:-}
if [ -z "$seed" ]; then
  commit=$(git rev-parse --short=7 HEAD 2>/dev/null || echo 1)
  seed=$(( (16#$commit % 2147483646) + 1 ))
fi
[ $smoke = 0 ] || echo "fuzz.sh: smoke run, seed $seed (MESHSEQ_FUZZ_SEED)"
logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT

run_one() {
  local t=$1 log=$logs/$1.log
  local dirs=() args=(-malloc_limit_mb="$(malloc_mb "$t")" -rss_limit_mb=2048 -timeout=20
                      -max_len="$(max_len "$t")" -print_final_stats=1 -max_total_time="$seconds")
  if [ $smoke = 1 ]; then
    local scratch=$logs/$t.corpus
    mkdir -p "$scratch"
    dirs=("$scratch")
    args+=(-artifact_prefix="$logs/$t-" -seed="$seed")
  else
    mkdir -p "$work/$t" "$work/artifacts/$t"
    dirs=("$work/$t")
    args+=(-artifact_prefix="$work/artifacts/$t/")
  fi
  for d in fuzz/corpus/$t fuzz/regressions/$t; do [ -d "$d" ] && dirs+=("$d"); done
  local start=$SECONDS status=0
  nice -n 19 "$build/fuzz/fuzz_$t" "${args[@]}" "${dirs[@]}" >"$log" 2>&1 || status=$?
  echo "$status $((SECONDS - start))" >"$logs/$t.result"
}

running=0
for t in "${targets[@]}"; do
  run_one "$t" &
  running=$((running + 1))
  if [ $running -ge "$jobs" ]; then wait -n || true; running=$((running - 1)); fi
done
wait

failed=0
printf '%-14s %12s %8s %9s %6s %8s  %s\n' target executions seconds exec/s new rss_mb result
for t in "${targets[@]}"; do
  log=$logs/$t.log
  read -r status wall <"$logs/$t.result"
  stat() { sed -n "s/^stat::$1: *//p" "$log" | tail -1; }
  execs=$(stat number_of_executed_units); rate=$(stat average_exec_per_sec)
  new=$(stat new_units_added); rss=$(stat peak_rss_mb)
  result=ok
  if [ "$status" != 0 ]; then
    result="FAILED (exit $status)"
    failed=1
  fi
  printf '%-14s %12s %8s %9s %6s %8s  %s\n' "$t" "${execs:-?}" "$wall" "${rate:-?}" "${new:-?}" "${rss:-?}" "$result"
  if [ "$status" != 0 ]; then
    # What the target printed (not libFuzzer's progress lines): an abort's
    # assertion or terminate message, a sanitizer report, the invariant.
    grep -v -E '^(#[0-9]+|INFO:|MS:|Done |stat::)' "$log" | grep -v '^ *$' | tail -40 | sed 's/^/    /'
    # The input itself, so that a failure seen only on another machine can
    # be replayed: `base64 -d > crash; build/fuzz/fuzz_replay TARGET crash`.
    for unit in $(sed -n 's/.*Test unit written to \([^ ]*\).*/\1/p' "$log"); do
      if [ -f "$unit" ] && [ "$(wc -c <"$unit")" -le 16384 ]; then
        echo "    input $(basename "$unit") (base64):"
        base64 -w 100 "$unit" | sed 's/^/    /'
      fi
    done
    [ $smoke = 1 ] || cp "$log" "$work/artifacts/$t/last.log"
  elif [ $smoke = 0 ]; then
    cp "$log" "$work/artifacts/$t/last.log"
  fi
done
# The plain closing line test runners end with (a target passes when it ran
# its inputs and found nothing).
bad=0
for t in "${targets[@]}"; do
  read -r status _ <"$logs/$t.result"
  [ "$status" = 0 ] || bad=$((bad + 1))
done
echo "fuzz: $(( ${#targets[@]} - bad )) passed, $bad failed"
exit $failed
