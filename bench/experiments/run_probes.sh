#!/usr/bin/env bash
# The measurements of docs/DECISIONS.md "Temporal transform: lifting or trajectory KLT
# (research)", as they were run (issue 17). Not part of the suite; takes about two hours on two
# cores.
#
# usage: bench/experiments/run_probes.sh klt|motion|quantizer|hybrid OUT_DIR
#   BUILD     build folder configured with -DMESHSEQ_BUILD_EXPERIMENTS=ON (default build)
#   DATA      the sequences (default ../shared/data)
#   BASELINE  the meshseq binary of commit 2ac5efe (motion, hybrid)
#   LIFT_BIN  meshseq built from 2ac5efe with lifting_quantizer.patch (quantizer)
# klt: one CSV per sequence and configuration (bench/experiments/klt_at_kg.py reads them).
set -euo pipefail
what=$1
out=$2
mkdir -p "$out"
BUILD=${BUILD:-build}
DATA=${DATA:-../shared/data}
probe=$BUILD/bench/experiments/klt_probe
motion=$BUILD/bench/experiments/motion_probe
seqs=${SEQS:-chicken cow horse-gallop samba}
fine=6.5,7,7.5,8,8.5,9,9.5,10,10.5,11

klt() {
  # tag, Q grid, sequences, options
  local tag=$1 q=$2 list=$3
  shift 3
  for s in $list; do
    nice "$probe" --obj "$DATA/$s/$s.obj" --pc2 "$DATA/$s/$s.pc2" --name "$s-$tag" --q "$q" "$@" >"$out/$s-$tag.csv"
  done
}

case $what in
  klt)
    for w in 16 32 64 128 256 0; do klt shared-w$w 7.5,8,8.5,9,9.5,10,10.5,11 "$seqs" --window $w; done
    for b in shared axis joint; do klt $b-256 7.5,8,8.5,9,9.5,10,10.5,11 "$seqs" --window 256 --even --basis $b; done
    for w in 32 64 128 256; do klt jw$w $fine "$seqs" --basis joint --window $w --even; done
    klt jw16 7,8,9,10,11 "$seqs" --basis joint --window 16 --even
    klt jw0 $fine chicken --basis joint --window 0
    klt jc0 $fine "$seqs" --basis joint --window 256 --even --center 0
    j="--basis joint --window 256 --even"
    c="cow samba"
    klt jbase 7,8,9,10,11 "$c" $j
    klt ja2 7,8,9,10,11 "$c" $j --alpha 2
    klt ja0.5 7,8,9,10,11 "$c" $j --alpha 0.5
    klt jc0-5 7,8,9,10,11 "$c" $j --center 0
    klt jmb2 7,8,9,10,11 "$c" $j --mean-beta 2
    klt jeach 7,8,9,10,11 "$c" $j --one-stream 0
    klt jlf0 7,8,9,10,11 "$c" $j --lf 0
    klt jkl0 7,8,9,10,11 "$c" $j --k-lambda 0
    klt jkl2 7,8,9,10,11 "$c" $j --k-lambda 2
    klt jse0.1 7,8,9,10,11 "$c" $j --step-exponent 0.1
    klt jse-0.1 7,8,9,10,11 "$seqs" $j --step-exponent -0.1
    klt jdz0.25 7,8,9,10,11 "$c" $j --own-quantizer --dead-zone 0.25
    klt jrdoq 7,8,9,10,11 "$c" $j --rdoq
    klt jc0oq0.12 7,8,9,10,11 "$c" $j --center 0 --own-quantizer --dead-zone 0.12
    klt jc0dz0.05 7,8,9,10,11 "$c" $j --center 0 --own-quantizer --dead-zone 0.05
    klt jc0k96 $fine "$c" $j --center 0 --max-k 96
    klt jc0lf20 7,8,9,10,11 "$c" $j --center 0 --lf 20
    ;;
  motion)
    for s in $seqs; do
      for mk in translation:1 translation:4 rigid:4 rigid:8 affine:1 affine:4 affine:8; do
        m=${mk%:*} k=${mk#*:} tag=$s-${mk/:/}
        json=$(nice "$motion" compensate --obj "$DATA/$s/$s.obj" --pc2 "$DATA/$s/$s.pc2" --out "$out/$tag.pc2" \
          --model "$m" --clusters "$k")
        sx=$(sed 's/.*"spread_original": \([^,]*\),.*/\1/' <<<"$json")
        sy=$(sed 's/.*"spread_compensated": \([^,]*\),.*/\1/' <<<"$json")
        echo "$json" >>"$out/$tag.txt"
        for e in 0.1 0.15 0.5; do
          et=$(python3 -c "print($e * $sx / $sy)")
          nice "$BASELINE" encode -i "$out/$tag.pc2" --mesh "$DATA/$s/$s.obj" -o "$out/$tag.msq" --kg "$et" -y >/dev/null
          nice "$BASELINE" decode -i "$out/$tag.msq" -o "$out/$tag-dec.pc2" -y >/dev/null
          kg=$(nice "$motion" kg --pc2 "$DATA/$s/$s.pc2" --comp "$out/$tag.pc2" --decoded "$out/$tag-dec.pc2")
          # bpvf = (8 bytes + parameter and label bits of the json) / (frames x vertices)
          echo "$e kg $kg bytes $(stat -c %s "$out/$tag.msq")" >>"$out/$tag.txt"
        done
        rm -f "$out/$tag.pc2" "$out/$tag-dec.pc2" "$out/$tag.msq"
      done
    done
    ;;
  quantizer)
    while read -r tag dz mu; do
      for s in $seqs; do
        for e in 0.1 0.15 0.5; do
          echo "$tag $s $e $(MESHSEQ_DZ_LEVELS=$dz MESHSEQ_RDOQ_MU=$mu nice "$LIFT_BIN" encode -i "$DATA/$s/$s.pc2" \
            --mesh "$DATA/$s/$s.obj" -o "$out/tmp.msq" --kg $e -y)" >>"$out/quantizer.txt"
        done
      done
    done <<'EOF'
dz0.12 0.12 0
dz0.20 0.20 0
dz0.05 0.05 0
dzlf0.05 0.05,0.12 0
dzhf1-0.25 0.12,0.25,0.12 0
dzfine 0.12,0.25,0.2,0.15,0.12 0
rdoq0.06 0.12 0.06
rdoq0.12 0.12 0.1155
rdoq0.2 0.12 0.2
EOF
    ;;
  hybrid)
    for s in samba cow; do
      for k in 8 32; do
        for q in 9 10.5; do
          tag=$s-k$k-q$q
          nice "$probe" --obj "$DATA/$s/$s.obj" --pc2 "$DATA/$s/$s.pc2" --name "$tag" --basis joint --window 256 --even \
            --max-k $k --q $q --write-residual "$out/$tag-res.pc2" >"$out/$tag.csv"
          # The residual at the KG target scaled to its spread (motion_probe prints both spreads).
          sr=$(nice "$motion" compensate --obj "$DATA/$s/$s.obj" --pc2 "$out/$tag-res.pc2" --out "$out/t.pc2" \
            --model translation --clusters 1 | sed 's/.*"spread_original": \([^,]*\),.*/\1/')
          sx=$(nice "$motion" compensate --obj "$DATA/$s/$s.obj" --pc2 "$DATA/$s/$s.pc2" --out "$out/t.pc2" \
            --model translation --clusters 1 | sed 's/.*"spread_original": \([^,]*\),.*/\1/')
          nice "$BASELINE" encode -i "$out/$tag-res.pc2" --mesh "$DATA/$s/$s.obj" -o "$out/$tag.msq" \
            --kg "$(python3 -c "print(0.15 * $sx / $sr)")" -y >/dev/null
          nice "$BASELINE" decode -i "$out/$tag.msq" -o "$out/$tag-dec.pc2" -y >/dev/null
          # bpvf = KLT bits without header and connectivity (csv: bpvf - file) + 8 bytes of the .msq
          echo "$tag kg $(nice "$motion" kg --pc2 "$DATA/$s/$s.pc2" --comp "$out/$tag-res.pc2" \
            --decoded "$out/$tag-dec.pc2") msq_bytes $(stat -c %s "$out/$tag.msq")" >>"$out/hybrid.txt"
          rm -f "$out/$tag-res.pc2" "$out/$tag-dec.pc2" "$out/t.pc2"
        done
      done
    done
    ;;
  *)
    echo "usage: $0 klt|motion|quantizer|hybrid OUT_DIR" >&2
    exit 2
    ;;
esac
