#!/usr/bin/env bash
# Checks that a change left the bitstream and the decoder's output alone:
# encodes the sequences of ../shared/data in both profiles (rate control to a
# KG target, a fixed quality, and the paper profile with clusters) and decodes
# each file, with two binaries, and compares the outputs byte for byte.
#   scripts/bitstream_check.sh --save DIR          # reference outputs of this build
#   scripts/bitstream_check.sh --compare DIR       # this build against them
# MESHSEQ_BIN names the binary (default build/tools/meshseq); SEQ... after the
# options chooses sequences (default: chicken cow horse-gallop samba).
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-}
dir=${2:-}
[ -n "$mode" ] && [ -n "$dir" ] || { echo "usage: $0 --save|--compare DIR [SEQ...]" >&2; exit 2; }
shift 2
seqs=("$@")
[ ${#seqs[@]} -gt 0 ] || seqs=(chicken cow horse-gallop samba)
bin=${MESHSEQ_BIN:-build/tools/meshseq}
data=${MESHSEQ_DATA_DIR:-../shared/data}
[ -d "$data" ] || { echo "bitstream_check: $data is absent: nothing to check" >&2; exit 0; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=$dir
[ "$mode" = --compare ] && out=$work
mkdir -p "$out"
# The lifting's bitstream (format version 2): a binary that has the trajectory
# KLT (the default profile's default since format version 3) is asked for the
# lifting, so that its files compare with those of older binaries.
lifting=""
"$bin" encode --help 2>/dev/null | grep -q -- --transform && lifting="--transform lifting"
configs=("default-kg:--kg 0.2" "default-q:--quality 8" "paper-kg:--profile paper --kg 0.2"
         "paper-q:--profile paper --quality 8" "default-bpvf:--bpvf 3 --gof 16")
for s in "${seqs[@]}"; do
  for c in "${configs[@]}"; do
    name=${c%%:*}
    # shellcheck disable=SC2086
    "$bin" encode -i "$data/$s/$s.pc2" --mesh "$data/$s/$s.obj" -o "$out/$s-$name.msq" -y $lifting ${c#*:} >/dev/null
    "$bin" decode -i "$out/$s-$name.msq" -o "$out/$s-$name.pc2" -y >/dev/null
  done
done
if [ "$mode" = --compare ]; then
  bad=0
  for f in "$out"/*; do
    if ! cmp -s "$f" "$dir/$(basename "$f")"; then
      echo "bitstream_check: $(basename "$f") differs" >&2
      bad=1
    fi
  done
  [ $bad = 0 ] && echo "bitstream_check: $(ls "$out" | wc -l) files identical"
  exit $bad
fi
echo "bitstream_check: $(ls "$out" | wc -l) reference files in $dir"
