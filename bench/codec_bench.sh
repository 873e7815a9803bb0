#!/usr/bin/env bash
# Throughput and peak memory of meshseq encode and decode (BENCHMARKS.md
# "Codec throughput and memory"): for each sequence and profile, encode to a KG-error target (rate
# control: a calibration pass and retries), encode in one pass at a fixed
# --quality, decode the first file to PC2, time each with GNU time (the whole
# process: reading the input, writing the output), and print a Markdown table.
#   bench/codec_bench.sh [--kg E] [--quality Q] [--runs N] [SEQ...]   (default: chicken samba)
# Where build/bench/rd/rd_baselines is built (the RD benchmark's Draco
# coder), a second table gives Draco 1.5 per frame's decode in the same run
# (level 7, 10 position bits: KG 0.13-0.17 % on the test sequences, the
# nearest to 0.2 % that is not coarser; file in, PC2 out, as meshseq's) and
# meshseq's default profile's decode throughput against it.
# SEQ names a folder of ../shared/data (NAME/NAME.pc2 + NAME.obj). The best
# of N runs (default 3) is kept; memory is the peak resident set size.
set -euo pipefail
cd "$(dirname "$0")/.."
kg=0.2
quality=9
runs=3
seqs=()
while [ $# -gt 0 ]; do
  case "$1" in
    --kg) kg=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --quality) quality=$2; shift 2 ;;
    *) seqs+=("$1"); shift ;;
  esac
done
[ ${#seqs[@]} -gt 0 ] || seqs=(chicken samba)
bin=${MESHSEQ_BIN:-build/tools/meshseq}
baselines=${MESHSEQ_RD_BASELINES:-build/bench/rd/rd_baselines}
declare -A default_decode sequence_vf
data=${MESHSEQ_DATA_DIR:-../shared/data}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# best_of N CMD...: prints "seconds maxrss_kib" of the fastest run. With
# FRESH=PATH, PATH is removed before each run: the decodes write a new file
# rather than replace one, because ext4 (auto_da_alloc) starts the writeback
# of a file renamed over an existing one inside rename(), a cost of the file
# system, not of the decoder. The timed runs start the command directly (wall
# time to the microsecond, the whole process: its start, reading the input,
# writing the output); the peak memory comes from one more run under GNU
# time, whose own start and wait would otherwise be timed too.
best_of() {
  local n=$1; shift
  local best=""
  for _ in $(seq "$n"); do
    [ -n "${FRESH:-}" ] && rm -f "$FRESH"
    local t0=$EPOCHREALTIME
    "$@" >/dev/null 2>&1
    local t1=$EPOCHREALTIME
    local s
    s=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.4f", b - a }')
    if [ -z "$best" ] || awk "BEGIN{exit !($s < $best)}"; then best=$s; fi
  done
  [ -n "${FRESH:-}" ] && rm -f "$FRESH"
  /usr/bin/time -f "%M" -o "$work/time" "$@" >/dev/null 2>&1
  local rss
  read -r rss < "$work/time"
  echo "$best $rss"
}

# vertex_frames PC2 OBJ: vertices x frames of the sequence.
vertex_frames() {
  "$bin" info -i "$1" --mesh "$2" --json | python3 -c 'import json,sys; j=json.load(sys.stdin); print(j["vertices"]*j["frames"])'
}

echo "| sequence | profile | bpvf | KG % | encode --kg s | encode --kg Mvf/s | encode --quality $quality Mvf/s | encode MiB | decode s | decode Mvf/s | decode MiB |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for s in "${seqs[@]}"; do
  pc2=$data/$s/$s.pc2
  obj=$data/$s/$s.obj
  vf=$(vertex_frames "$pc2" "$obj")
  sequence_vf[$s]=$vf
  for p in default paper; do
    read -r es em < <(best_of "$runs" "$bin" encode -i "$pc2" --mesh "$obj" -o "$work/x.msq" -y --kg "$kg" --profile "$p" -r "$work/r.json")
    read -r qs _ < <(best_of "$runs" "$bin" encode -i "$pc2" --mesh "$obj" -o "$work/q.msq" -y --quality "$quality" --profile "$p")
    read -r ds dm < <(FRESH="$work/x.pc2" best_of "$runs" "$bin" decode -i "$work/x.msq" -o "$work/x.pc2")
    read -r bpvf kgv < <(python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); print("%.3f %.3f" % (j["bpvf"], j["kg_error_percent"]))' "$work/r.json")
    awk -v s="$s" -v p="$p" -v b="$bpvf" -v k="$kgv" -v es="$es" -v qs="$qs" -v em="$em" -v ds="$ds" -v dm="$dm" -v vf="$vf" \
      'BEGIN { printf "| %s | %s | %s | %s | %.2f | %.1f | %.1f | %.0f | %.3f | %.1f | %.0f |\n", s, p, b, k, es, vf/es/1e6, vf/qs/1e6, em/1024, ds, vf/ds/1e6, dm/1024 }'
    [ "$p" = default ] && default_decode[$s]=$ds
  done
done
[ -x "$baselines" ] || exit 0
echo
echo "| sequence | Draco bpvf | Draco KG % | Draco decode s | Draco decode Mvf/s | meshseq default / Draco decode |"
echo "| --- | --- | --- | --- | --- | --- |"
for s in "${seqs[@]}"; do
  pc2=$data/$s/$s.pc2
  obj=$data/$s/$s.obj
  vf=${sequence_vf[$s]}
  "$baselines" draco encode -i "$pc2" --mesh "$obj" -o "$work/d.drc" --qp 10 >/dev/null
  "$baselines" draco ids -i "$pc2" --mesh "$obj" -o "$work/d.drc.ids" --qp 10 >/dev/null
  read -r dd _ < <(FRESH="$work/d.pc2" best_of "$runs" "$baselines" draco decode -i "$work/d.drc" --ids "$work/d.drc.ids" -o "$work/d.pc2")
  "$baselines" draco decode -i "$work/d.drc" --ids "$work/d.drc.ids" -o "$work/d.pc2" >/dev/null
  read -r bpvf kgv < <("$bin" eval -i "$pc2" -t "$work/d.pc2" --mesh "$obj" --json | python3 -c '
import json, os, sys
j = json.load(sys.stdin)
print("%.3f %.3f" % (8.0 * os.path.getsize(sys.argv[1]) / (j["vertices"] * j["frames"]), j["kg_error_percent"]))' "$work/d.drc")
  rm -f "$work/d.pc2"
  awk -v s="$s" -v b="$bpvf" -v k="$kgv" -v dd="$dd" -v md="${default_decode[$s]}" -v vf="$vf" \
    'BEGIN { printf "| %s | %s | %s | %.3f | %.1f | %.1fx |\n", s, b, k, dd, vf/dd/1e6, dd/md }'
done
