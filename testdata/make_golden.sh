#!/usr/bin/env bash
# Writes the golden files of format version N into testdata/vN/ with today's
# encoder (testdata/README.md): small generated inputs (golden_input), each
# encoded with one set of options, and its decoded output stored next to it
# (NAME.msq, NAME.expected.pc2, and NAME.expected.obj for the faces).
#
#   testdata/make_golden.sh N        # after scripts/build.sh (or cmake --build build)
#
# N must be the version today's encoder writes, and testdata/vN/ must not
# exist: the files of a released version are never regenerated (a decoder
# must keep reading them as they are); a new version gets a new folder.
# MESHSEQ_BUILD_DIR names the build (default build/), which must have the
# targets meshseq and golden_input.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -ne 1 ] || ! [[ $1 =~ ^[0-9]+$ ]]; then
  echo "usage: testdata/make_golden.sh VERSION" >&2
  exit 2
fi
version=$1
build=${MESHSEQ_BUILD_DIR:-build}
meshseq=$build/tools/meshseq
golden_input=$build/testdata/golden_input
for tool in "$meshseq" "$golden_input"; do
  [ -x "$tool" ] || { echo "make_golden: $tool not found (cmake --build $build --target meshseq golden_input)" >&2; exit 1; }
done
out=testdata/v$version
if [ -e "$out" ]; then
  echo "make_golden: $out exists; golden files of a version are never regenerated (testdata/README.md)" >&2
  exit 1
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The version this encoder writes must be the one asked for.
"$golden_input" tube 2 "$tmp/probe.glb"
"$meshseq" encode -i "$tmp/probe.glb" -o "$tmp/probe.msq" >/dev/null
written=$("$meshseq" info -i "$tmp/probe.msq" --json | python3 -c 'import json, sys; print(json.load(sys.stdin)["version"])')
if [ "$written" != "$version" ]; then
  echo "make_golden: this encoder writes format version $written, not $version" >&2
  exit 1
fi

mkdir -p "$tmp/v"
# name | input (kind frames extension) | encode options. The tube is the
# sample animation at 6 x 5 vertices, the grid the tests' folded 6 x 5 grid;
# a .pc2 input has no faces (a point cloud). The default GOF is 32 frames
# with 4 levels, so 20 frames are one GOF; "--gof 8 --levels 2" on 19 frames
# gives GOFs of 8, 8 and 3 frames.
if [ "$version" = 2 ]; then
  cases=(
    "default|tube 20 glb|"
    "paper|tube 20 glb|--profile paper --clusters 1"
    "paper-clusters|tube 20 glb|--profile paper --clusters 4"
    "gofs-default|tube 19 glb|--gof 8 --levels 2"
    "gofs-paper-clusters|tube 19 glb|--profile paper --clusters 4 --gof 8 --levels 2"
    "no-vertex-order|grid 20 glb|--no-vertex-order"
    "no-compensation|grid 20 glb|--no-compensation"
    "point-cloud|tube 20 pc2|"
    "one-frame|tube 1 glb|"
    "keep-model|tube 19 glb|--kg 0.5 --keep-model --gof 8 --levels 2"
    "bpvf|grid 20 glb|--bpvf 6"
    "kg-paper|tube 20 glb|--profile paper --kg 1"
    "quality|grid 20 glb|--quality 12"
  )
else
  # Version 3: the trajectory KLT (files with the lifting stay version 2).
  # Windows of 8, 8, 3 frames, of 1 frame, of 7, 7, 6, and a window asked
  # longer than the sequence.
  cases=(
    "default|tube 20 glb|"
    "windows|tube 19 glb|--window 8"
    "window-of-one|tube 5 glb|--window 1"
    "odd-windows|grid 20 glb|--window 7"
    "long-window|tube 12 glb|--window 200"
    "no-vertex-order|grid 20 glb|--no-vertex-order"
    "point-cloud|tube 20 pc2|"
    "one-frame|tube 1 glb|"
    "bpvf|grid 20 glb|--bpvf 6"
    "kg|tube 20 glb|--kg 0.5"
    "quality|grid 20 glb|--quality 12"
  )
fi
for c in "${cases[@]}"; do
  IFS='|' read -r name input options <<<"$c"
  read -r kind frames ext <<<"$input"
  "$golden_input" "$kind" "$frames" "$tmp/$name.$ext"
  # shellcheck disable=SC2086  # the options are words
  "$meshseq" encode -i "$tmp/$name.$ext" -o "$tmp/v/$name.msq" $options >/dev/null
  # The expected output: every frame as PC2 (float32 as decoded), and for a
  # mesh the faces as the decoder orders them, in the OBJ of frame 0.
  "$meshseq" decode -i "$tmp/v/$name.msq" -o "$tmp/v/$name.expected.pc2" >/dev/null
  if [ "$ext" != pc2 ]; then
    "$meshseq" decode -i "$tmp/v/$name.msq" -o "$tmp/frames-$name/f_%04d.obj" >/dev/null
    mv "$tmp/frames-$name/f_0001.obj" "$tmp/v/$name.expected.obj"
  fi
  printf '%-20s %-12s %-55s %6d bytes\n' "$name" "$kind $frames" "${options:-(defaults)}" \
    "$(stat -c %s "$tmp/v/$name.msq")"
done
mv "$tmp/v" "$out"
echo "make_golden: wrote $out ($(du -sk "$out" | cut -f1) KB); add it to git and to the table of testdata/README.md"
