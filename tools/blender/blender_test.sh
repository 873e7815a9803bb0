#!/usr/bin/env bash
# ctest blender_gltf_import: Blender (Debian's `blender`, not in
# scripts/deps.sh: about 90 MB with 150 packages) imports meshseq's
# --gltf-compression none file of the generated sample headless; shape keys
# and frames' positions must equal meshseq's evaluation (import_check.py).
# Skips (exit 77) where blender is not installed.
set -euo pipefail
bin=${1:?meshseq binary}
work=${2:?work folder}
here=$(cd "$(dirname "$0")" && pwd)
blender=${MESHSEQ_BLENDER:-blender}
if ! command -v "$blender" >/dev/null; then
  echo "SKIPPED: blender not found (apt-get install blender python3-numpy to run the Blender import test)"
  exit 77
fi
# Blender's glTF importer needs numpy in Debian's Python, which the blender
# package only recommends.
if ! /usr/bin/python3 -c "import numpy" 2>/dev/null; then
  echo "SKIPPED: python3-numpy not installed (Blender's glTF importer needs it: apt-get install python3-numpy)"
  exit 77
fi
rm -rf "$work"
mkdir -p "$work"
"$bin" demo -o "$work/demo" >/dev/null
"$bin" encode -i "$work/demo/sample.glb" -o "$work/sample-none.glb" --kg 0.5 --gltf-compression none -r "$work/r.json" -y
"$bin" convert -i "$work/sample-none.glb" -o "$work/sample-none.pc2" -y >/dev/null
fps=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['frame_rate'])" <("$bin" info -i "$work/sample-none.glb" --json))
targets=$(python3 -c "import json,sys; print(sum(r['targets'] for r in json.load(open(sys.argv[1]))['ranges']))" "$work/r.json")
status=0
"$blender" -b --factory-startup --python-exit-code 1 --python "$here/import_check.py" -- \
  "$work/sample-none.glb" "$work/sample-none.pc2" "$fps" "$targets" >"$work/blender.log" 2>&1 || status=$?
# Blender's own chatter left out.
grep -E "^blender_test|Error|error" "$work/blender.log" || true
exit $status
