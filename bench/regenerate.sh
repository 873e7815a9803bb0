#!/usr/bin/env bash
# Reruns every measurement of BENCHMARKS.md at the current commit and writes
# each section between its markers (<!-- NAME:begin --> ... <!-- NAME:end -->),
# so that the whole document comes from one commit and one sitting:
#
#   bench/regenerate.sh [--only NAME,NAME] [--runs N]
#
# Sections, in this order (NAME: command; about how long on 2 cores):
#   codec         bench/codec_bench.sh --runs N, the four sequences (timing; 4 min), and again with
#                 MESHSEQ_BASELINE_BIN (an older build) where that is set
#   memory        peak RSS of chicken's 400 frames against its first and last 200 (3 min)
#   latency       build/bench/bench_latency: open to the first frame, seeks (timing; 1 min)
#   wasm          web/bench/run.sh 9: native, Node and Chromium, threads and one (timing; 4 min)
#   connectivity  build/bench/bench_connectivity --table-only (timing; 1 min)
#   rate          bench/rate_control.sh sweep (15 min)
#   uniform       bench/rate_control.sh uniform (20 min)
#   rd            scripts/rd_benchmark.sh, every coder (40 min)
# The timed ones come first: run this when nothing else runs on the machine
# (no builds, no tests, no other benchmark), or the figures measure the
# neighbours. Needs ../shared/data (MESHSEQ_DATA_DIR), the Release build
# (built here with scripts/build.sh), emscripten, node and chromium for wasm.
# The work tree should be clean: the sections name the commit they measured.
set -euo pipefail
cd "$(dirname "$0")/.."
only=codec,memory,latency,wasm,connectivity,rate,uniform,rd
runs=5
while [ $# -gt 0 ]; do
  case "$1" in
    --only) only=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    -h|--help) sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "regenerate: unknown argument $1" >&2; exit 2 ;;
  esac
done
wanted() { [[ ",$only," == *",$1,"* ]]; }
build=${MESHSEQ_BUILD_DIR:-build}
data=${MESHSEQ_DATA_DIR:-../shared/data}
doc=BENCHMARKS.md
[ -d "$data/chicken" ] || { echo "regenerate: no real data in $data (set MESHSEQ_DATA_DIR)" >&2; exit 1; }
if [ -n "$(git status --porcelain --untracked-files=no)" ]; then
  echo "regenerate: note: the work tree has changes; the sections will name commit $(git rev-parse --short HEAD)" >&2
fi
scripts/build.sh >/dev/null

commit=$(git rev-parse --short HEAD)
today=$(date +%F)
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)
mem=$(awk '/^MemTotal/ { printf "%.0f GiB", $2 / 1024 / 1024 }' /proc/meminfo)
machine="$(nproc) cores ($cpu), $mem, $(uname -sr), $(g++ --version | head -1)"
run_line() { echo "Run: $today, commit $commit, on $machine."; }

# section NAME: replaces the text between NAME's markers in BENCHMARKS.md with stdin.
section() {
  SECTION_TEXT=$(cat) python3 -c '
import os, sys
path, name = sys.argv[1], sys.argv[2]
begin, end = "<!-- %s:begin -->" % name, "<!-- %s:end -->" % name
text = open(path).read()
if begin not in text or end not in text:
    raise SystemExit("regenerate: %s has no %s ... %s" % (path, begin, end))
head, rest = text.split(begin, 1)
_, tail = rest.split(end, 1)
open(path, "w").write(head + begin + "\n" + os.environ["SECTION_TEXT"].strip("\n") + "\n" + end + tail)
' "$doc" "$1"
  echo "regenerate: wrote section $1"
}

if wanted codec; then
  seqs=(chicken cow horse-gallop samba)
  table=$(bench/codec_bench.sh --runs "$runs" "${seqs[@]}")
  # MESHSEQ_BASELINE_BIN (with MESHSEQ_BASELINE_NAME, its commit): the same
  # benchmark of an older build in the same run, for a comparison within one
  # hour (this machine's speed varies between hours).
  baseline=""
  if [ -n "${MESHSEQ_BASELINE_BIN:-}" ]; then
    baseline="The same benchmark in the same run with a build of commit ${MESHSEQ_BASELINE_NAME:-unknown} (its default profile codes the lifting):

$(MESHSEQ_BIN=$MESHSEQ_BASELINE_BIN bench/codec_bench.sh --runs "$runs" "${seqs[@]}")"
  fi
  section codec <<EOF
Command:

    bench/codec_bench.sh --runs $runs ${seqs[*]}

$(run_line)

$table

$baseline
EOF
fi

if wanted memory; then
  work=$(mktemp -d)
  # The first and the last 200 frames of chicken.pc2 (the default profile's
  # KLT codes every input here in windows of 200 frames; its memory grows
  # with the window and with the window's components, which the last 200
  # frames have more of): its 32-byte header with the frame count (bytes
  # 28-31; the vertex count is at 16) rewritten, then 200 frames.
  python3 - "$data/chicken/chicken.pc2" "$work" <<'EOF'
import struct, sys
src, out = sys.argv[1], sys.argv[2]
with open(src, "rb") as f:
    head = bytearray(f.read(32))
    vertices = struct.unpack_from("<i", head, 16)[0]
    struct.pack_into("<i", head, 28, 200)
    first = f.read(200 * vertices * 12)
    last = f.read(200 * vertices * 12)
for name, body in (("first200", first), ("last200", last)):
    with open(f"{out}/{name}.pc2", "wb") as g:
        g.write(head + body)
EOF
  # peak CMD...: the median over 5 runs of CMD's peak RSS in KB (it varies by
  # a few hundred KB with the threads' timing); stops the script if CMD fails.
  peak() {
    local runs=()
    for _ in 1 2 3 4 5; do
      rm -f "$work/out.pc2"
      /usr/bin/time -f %M -o "$work/rss" "$@" >/dev/null 2>"$work/err" || { cat "$work/err" >&2; exit 1; }
      runs+=("$(tail -1 "$work/rss")")
    done
    printf '%s\n' "${runs[@]}" | sort -n | sed -n 3p
  }
  rows=""
  declare -A enc dec
  for p in default paper; do
    for n in all first200 last200; do
      pc2=$data/chicken/chicken.pc2
      [ "$n" != all ] && pc2=$work/$n.pc2
      enc[$n]=$(peak "$build/tools/meshseq" encode -i "$pc2" --mesh "$data/chicken/chicken.obj" -o "$work/c$n.msq" \
        -y --kg 0.2 --profile "$p")
      dec[$n]=$(peak "$build/tools/meshseq" decode -i "$work/c$n.msq" -o "$work/out.pc2")
    done
    rows+=$(awk -v p="$p" -v a="${enc[all]}" -v b="${enc[first200]}" -v c="${enc[last200]}" \
      -v d="${dec[all]}" -v e="${dec[first200]}" -v f="${dec[last200]}" 'BEGIN {
      printf "| encode, %s profile | %d KB | %d KB | %.3f | %d KB | %.3f |\n", p, a, b, a / b, c, a / c
      printf "| decode, %s profile | %d KB | %d KB | %.3f | %d KB | %.3f |\n", p, d, e, d / e, f, d / f }')$'\n'
  done
  rm -rf "$work"
  section memory <<EOF
Command (in bench/regenerate.sh): \`/usr/bin/time -f %M meshseq encode -i chicken.pc2 --mesh chicken.obj -o c.msq
--kg 0.2 --profile P\`, then \`meshseq decode -i c.msq -o c.pc2\`, the median of 5 runs; the 200-frame
inputs are the first and the last 200 frames of chicken.pc2 (its header's frame count rewritten).
Paper profile: GOFs of 32 frames; default profile (trajectory KLT): windows of 200 frames at every
length (the 400 frames' first window is the first 200 frames', its second the last 200's).

$(run_line)

| | 400 frames | first 200 | ratio | last 200 | ratio |
| --- | ---: | ---: | ---: | ---: | ---: |
$rows
EOF
fi

if wanted latency; then
  work=$(mktemp -d)
  files=()
  for s in chicken samba; do
    for c in "klt:" "lifting:--transform lifting" "paper:--profile paper"; do
      name=${c%%:*}
      # shellcheck disable=SC2086 # the options are words
      "$build/tools/meshseq" encode -i "$data/$s/$s.pc2" --mesh "$data/$s/$s.obj" -o "$work/$s-$name.msq" -y \
        --kg 0.2 ${c#*:} >/dev/null
      files+=("$work/$s-$name.msq")
    done
  done
  table=$("$build/bench/bench_latency" --runs 5 "${files[@]}")
  rm -rf "$work"
  section latency <<EOF
Command (in bench/regenerate.sh): \`meshseq encode -i NAME.pc2 --mesh NAME.obj -o NAME-C.msq --kg 0.2\` with
C = klt (the default profile), lifting (\`--transform lifting\`), paper (\`--profile paper\`), then
\`build/bench/bench_latency --runs 5 FILES\`.

$(run_line)

$table
EOF
fi

if wanted wasm; then
  scripts/build_wasm.sh >/dev/null
  rm -rf "$build/web-bench"
  engines=$(web/bench/run.sh 9)
  section wasm <<EOF
Command:

    scripts/build.sh && scripts/build_wasm.sh && rm -rf build/web-bench && web/bench/run.sh 9

$(run_line) Node $(node --version); $(chromium --version 2>/dev/null | head -1).

$engines
EOF
fi

if wanted connectivity; then
  tables=$("$build/bench/bench_connectivity" --data "$data" --table-only)
  section connectivity <<EOF
Command:

    build/bench/bench_connectivity --data ../shared/data --table-only

$(run_line)

$tables
EOF
fi

# These write their own sections (their markers) and result files.
if wanted rate; then nice bench/rate_control.sh sweep --md "$doc" --no-build; fi
if wanted uniform; then nice bench/rate_control.sh uniform --md "$doc" --no-build; fi
if wanted rd; then nice scripts/rd_benchmark.sh --no-build; fi
echo "regenerate: $doc at commit $commit; the hand-written notes under each table quote numbers: check them"
