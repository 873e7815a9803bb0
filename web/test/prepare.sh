#!/usr/bin/env bash
# Makes the files the web tests read, in $MESHSEQ_WEB_TEST_DIR, with the
# native tool: the generated sample (demo: sample.glb, sample.msq) and, where
# ../shared/data is present, chicken at KG 0.2 % (each also with --profile
# paper: NAME-paper.msq); each .msq decoded natively to
# .pc2 (the bits the WASM decoder must equal) and evaluated (`eval --json`: the
# KG error the viewer must show). Redone when the meshseq binary is newer.
# Also sample-long.msq: the sample played 16 times over (1600 frames, GOFs of
# 16: 100 GOFs) for the loader's memory test (loader.test.mjs).
set -euo pipefail
bin=${MESHSEQ_BINARY:?}
dir=${MESHSEQ_WEB_TEST_DIR:?}
data=${MESHSEQ_DATA_DIR:-}
mkdir -p "$dir"
fresh() { [ -f "$1" ] && [ "$1" -nt "$bin" ]; }

if ! fresh "$dir/sample.eval.json"; then
  "$bin" demo -o "$dir/demo" >/dev/null
  cp "$dir/demo/sample.glb" "$dir/"
  # The GOF-by-GOF tests (streaming, seeking across GOFs, a damaged GOF)
  # need GOFs: the lifting's (GOFs of 32). The default transform (one
  # window of the trajectory KLT) is sample-klt.msq.
  "$bin" encode -i "$dir/sample.glb" -o "$dir/sample.msq" --transform lifting --kg 0.2 -y >/dev/null
  "$bin" encode -i "$dir/sample.glb" -o "$dir/sample-klt.msq" --kg 0.2 -y >/dev/null
  "$bin" decode -i "$dir/sample-klt.msq" -o "$dir/sample-klt.native.pc2" -y >/dev/null
  "$bin" decode -i "$dir/sample.msq" -o "$dir/sample.native.pc2" -y >/dev/null
  "$bin" eval -i "$dir/sample.glb" -t "$dir/sample.msq" --json >"$dir/sample.eval.json"
  # The original in the other formats the viewer reads (reference.test.mjs).
  "$bin" convert -i "$dir/sample.glb" -o "$dir/sample.pc2" -y >/dev/null
  "$bin" convert -i "$dir/sample.glb" -o "$dir/sample.mdd" -y >/dev/null
  rm -rf "$dir/sample-obj"
  "$bin" convert -i "$dir/sample.glb" -o "$dir/sample-obj/" -y >/dev/null
  # The paper profile codes its coefficients differently (multi-symbol
  # models): the WASM decoder must equal the native one there too.
  "$bin" encode -i "$dir/sample.glb" -o "$dir/sample-paper.msq" --profile paper --kg 0.2 -y >/dev/null
  "$bin" decode -i "$dir/sample-paper.msq" -o "$dir/sample-paper.native.pc2" -y >/dev/null
fi
echo "prepare: sample ready"

if ! fresh "$dir/sample-long.msq"; then
  node "$(dirname "$0")/tile_pc2.mjs" "$dir/sample.pc2" "$dir/sample-long.pc2" 16
  "$bin" encode -i "$dir/sample-long.pc2" --mesh "$dir/sample-obj/frame_0001.obj" -o "$dir/sample-long.msq" --transform lifting --gof 16 -y >/dev/null
  rm "$dir/sample-long.pc2"
fi
echo "prepare: sample-long ready"

chicken=$data/chicken
if [ -f "$chicken/chicken.pc2" ] && [ -f "$chicken/chicken.obj" ]; then
  if ! fresh "$dir/chicken.eval.json"; then
    "$bin" encode -i "$chicken/chicken.pc2" --mesh "$chicken/chicken.obj" -o "$dir/chicken.msq" --kg 0.2 -y >/dev/null
    "$bin" decode -i "$dir/chicken.msq" -o "$dir/chicken.native.pc2" -y >/dev/null
    "$bin" eval -i "$chicken/chicken.pc2" -t "$dir/chicken.msq" --json >"$dir/chicken.eval.json"
    "$bin" encode -i "$chicken/chicken.pc2" --mesh "$chicken/chicken.obj" -o "$dir/chicken-paper.msq" --profile paper --kg 0.2 -y >/dev/null
    "$bin" decode -i "$dir/chicken-paper.msq" -o "$dir/chicken-paper.native.pc2" -y >/dev/null
  fi
  echo "prepare: chicken ready"
else
  echo "prepare: $chicken not found: the chicken tests will skip"
fi
