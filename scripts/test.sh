#!/usr/bin/env bash
# One command: install what is missing, build, and run the whole test suite
# (what .ci/run runs). Three steps, each timed:
#   release  the Release build in build/ and every test (ctest)
#   asan     the same suite under ASan + UBSan in build-asan/, less the web
#            tests (they test the WASM build and the browser); with clang
#            this is also the fuzz build (MESHSEQ_FUZZ=ON: clang, ASan, UBSan,
#            libFuzzer's coverage, _GLIBCXX_ASSERTIONS), else g++ with
#            MESHSEQ_SANITIZE=ON
#   fuzz     each libFuzzer target over its committed corpus and regressions
#            (one target per core at a time),
#            then a few seconds of mutation (scripts/fuzz.sh --smoke, in
#            build-asan/); skipped with a note where clang++ is missing
# MESHSEQ_TEST_STEPS="release asan fuzz" chooses steps (in that order);
# MESHSEQ_SANITIZE=1 runs the asan step alone, as before. The sanitizers stop
# at the first error (-fno-sanitize-recover), so a finding fails its test.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
steps=${MESHSEQ_TEST_STEPS:-release asan fuzz}
[ "${MESHSEQ_SANITIZE:-0}" = 1 ] && steps=asan
jobs=$(nproc)
asan_build=${MESHSEQ_ASAN_BUILD_DIR:-build-asan}
total_start=$SECONDS
summary=()
for step in $steps; do
  start=$SECONDS
  echo "== test.sh: $step"
  case "$step" in
    release)
      build=${MESHSEQ_BUILD_DIR:-build}
      MESHSEQ_BUILD_DIR=$build scripts/build.sh
      ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 600
      ;;
    asan)
      build=$asan_build
      if command -v clang++ >/dev/null; then
        MESHSEQ_FUZZ_BUILD_DIR=$build MESHSEQ_FUZZ_WITH_TESTS=1 scripts/fuzz.sh --build-only
      else
        MESHSEQ_BUILD_DIR=$build MESHSEQ_BUILD_TYPE=RelWithDebInfo scripts/build.sh \
          -DMESHSEQ_SANITIZE=ON -DMESHSEQ_BUILD_BENCH=OFF -DMESHSEQ_BUILD_WASM=OFF
      fi
      ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0} \
      UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1} \
        ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 900 -E '^web_'
      ;;
    fuzz)
      if command -v clang++ >/dev/null; then
        MESHSEQ_FUZZ_BUILD_DIR=$asan_build MESHSEQ_FUZZ_WITH_TESTS=1 \
          scripts/fuzz.sh --smoke --time "${MESHSEQ_FUZZ_SECONDS:-5}" --jobs "$jobs"
      else
        echo "test.sh: clang++ not found: the fuzz smoke run is skipped (scripts/deps.sh installs clang)"
      fi
      ;;
    *)
      echo "test.sh: unknown step $step (release, asan, fuzz)" >&2
      exit 2
      ;;
  esac
  summary+=("$step $((SECONDS - start)) s")
done
printf 'test.sh: %s; total %d s\n' "$(IFS=,; echo "${summary[*]}" | sed 's/,/, /g')" $((SECONDS - total_start))
