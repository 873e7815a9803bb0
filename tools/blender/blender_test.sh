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
  echo "SKIPPED: blender not found (apt-get install blender to run the Blender import test)"
  exit 77
fi
rm -rf "$work"
mkdir -p "$work"
"$bin" demo -o "$work/demo" >/dev/null
"$bin" encode -i "$work/demo/sample.glb" -o "$work/sample-none.glb" --kg 0.5 --gltf-compression none -r "$work/r.json" -y
"$bin" convert -i "$work/sample-none.glb" -o "$work/sample-none.pc2" -y >/dev/null
fps=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['frame_rate'])" <("$bin" info -i "$work/sample-none.glb" --json))
targets=$(python3 -c "import json,sys; print(sum(r['targets'] for r in json.load(open(sys.argv[1]))['ranges']))" "$work/r.json")
"$blender" -b --factory-startup --python-exit-code 1 --python "$here/import_check.py" -- \
  "$work/sample-none.glb" "$work/sample-none.pc2" "$fps" "$targets" 2>&1 | grep -E "^blender_test|Error|error" || true
# The result, from Blender's exit status (grep above only filters its chatter).
"$blender" -b --factory-startup --python-exit-code 1 --python "$here/import_check.py" -- \
  "$work/sample-none.glb" "$work/sample-none.pc2" "$fps" "$targets" >/dev/null 2>&1
