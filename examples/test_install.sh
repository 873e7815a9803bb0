#!/usr/bin/env bash
# The install_consumer test (cmake/install.cmake): installs the build to a
# prefix inside the build tree and uses it as a user would.
#   1. the installed tree: exactly the public headers, each compiling alone
#      (C++20; meshseq_c.h also as C99), the libraries, the CMake package,
#      the pkg-config files
#   2. examples/consumer configured with find_package(meshseq) and built,
#      its three programs run (C++ round trip, C round trip, decoder-only)
#   3. the same programs compiled with `pkg-config --cflags --libs` alone
#   4. the installed tool, and `meshseq view` serving the installed viewer
#      (when the WASM decoder and three.js were there to install), every
#      import of its scripts resolving inside the installed tree
#   5. the installed Python module (when it was built)
# Usage: test_install.sh BUILD_DIR WORK_DIR. Environment (set by ctest):
# MESHSEQ_LIBDIR (lib), MESHSEQ_PYTHON_DIR, MESHSEQ_PYTHON.
set -euo pipefail
build=${1:?usage: test_install.sh BUILD_DIR WORK_DIR}
work=${2:?usage: test_install.sh BUILD_DIR WORK_DIR}
src=$(cd "$(dirname "$0")" && pwd)/consumer
libdir=${MESHSEQ_LIBDIR:-lib}
python=${MESHSEQ_PYTHON:-/usr/bin/python3}
prefix=$work/prefix
step() { echo "== test_install: $*"; }
fail() {
  echo "test_install: FAILED: $*" >&2
  exit 1
}

rm -rf "$work"
mkdir -p "$work"
step "cmake --install $build --prefix $prefix"
cmake --install "$build" --prefix "$prefix" >"$work/install.log"

step "the installed headers, each alone"
headers=$(cd "$prefix/include/meshseq" && ls)
[ "$headers" = "$(printf 'meshseq.h\nmeshseq_c.h\nversion.h')" ] || fail "installed headers: $headers"
for h in meshseq.h meshseq_c.h version.h; do
  echo "#include <meshseq/$h>" | c++ -std=c++20 -fsyntax-only -Wall -Wextra -Wpedantic -Werror \
    -I"$prefix/include" -x c++ - || fail "$h does not compile alone (C++20)"
done
for h in meshseq_c.h version.h; do
  printf '#include <meshseq/%s>\nint check_%s;\n' "$h" "${h%.h}" | cc -std=c99 -fsyntax-only -Wall -Wextra -Wpedantic -Werror \
    -I"$prefix/include" -x c - || fail "$h does not compile alone (C99)"
done
for f in "$libdir/cmake/meshseq/meshseqConfig.cmake" "$libdir/cmake/meshseq/meshseqConfigVersion.cmake" \
  "$libdir/pkgconfig/meshseq.pc" "$libdir/pkgconfig/meshseq-decoder.pc" bin/meshseq; do
  [ -f "$prefix/$f" ] || fail "$f is not installed"
done
ls "$prefix/$libdir"/libmeshseq.* "$prefix/$libdir"/libmeshseq_decoder.* >/dev/null || fail "libraries not installed"
if grep -rq -- "$(cd "$build" && pwd)" "$prefix/$libdir/cmake" "$prefix/$libdir/pkgconfig"; then
  fail "the package files name the build tree"
fi

run_programs() {
  local dir=$1
  "$dir/roundtrip" || fail "$dir/roundtrip"
  "$dir/roundtrip_c" "$dir/c.msq" || fail "$dir/roundtrip_c"
  "$dir/decode_only" "$dir/c.msq" || fail "$dir/decode_only"
  if "$dir/decode_only" "$dir/missing.msq" 2>/dev/null; then fail "decode_only read a missing file"; fi
}

step "examples/consumer with find_package(meshseq)"
cmake -S "$src" -B "$work/cmake" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release >"$work/configure.log" ||
  { cat "$work/configure.log"; fail "configure with find_package"; }
cmake --build "$work/cmake" -j2 >"$work/build.log" || { cat "$work/build.log"; fail "build with find_package"; }
run_programs "$work/cmake"

step "the same programs with pkg-config"
command -v pkg-config >/dev/null || fail "pkg-config not found (apt-get install pkg-config)"
export PKG_CONFIG_PATH="$prefix/$libdir/pkgconfig"
mkdir -p "$work/pkgconfig"
# A prefix off the loader's path: shared libraries are found through an rpath.
rpath=-Wl,-rpath,$(pkg-config --variable=libdir meshseq)
# shellcheck disable=SC2046  # pkg-config's output is a list of flags
{
  c++ -std=c++20 -O2 "$src/roundtrip.cpp" -o "$work/pkgconfig/roundtrip" $(pkg-config --cflags --libs meshseq) "$rpath"
  cc -std=c99 -O2 "$src/roundtrip_c.c" -o "$work/pkgconfig/roundtrip_c" $(pkg-config --cflags --libs meshseq) -lm \
    "$rpath"
  cc -std=c99 -O2 "$src/decode_only.c" -o "$work/pkgconfig/decode_only" $(pkg-config --cflags --libs meshseq-decoder) \
    "$rpath"
} || fail "build with pkg-config"
run_programs "$work/pkgconfig"
# The prefix moves: the .pc files find it from where they are.
mv "$prefix" "$work/moved"
PKG_CONFIG_PATH="$work/moved/$libdir/pkgconfig" pkg-config --cflags meshseq | grep -q -- "-I$work/moved/" ||
  fail "meshseq.pc does not follow a moved prefix"
mv "$work/moved" "$prefix"

step "the installed tool"
"$prefix/bin/meshseq" --version
"$prefix/bin/meshseq" info -i "$work/cmake/c.msq" >/dev/null || fail "meshseq info"
viewer=$prefix/share/meshseq/viewer
if [ -f "$viewer/dist/msq_wasm.wasm" ] && [ -f "$viewer/node_modules/three/build/three.module.js" ]; then
  step "meshseq view serves the installed viewer"
  "$python" - "$viewer" <<'EOF' || fail "an import of the installed viewer does not resolve"
import pathlib, re, sys
root = pathlib.Path(sys.argv[1])
maps = {"three": root / "node_modules/three/build/three.module.js", "meshseq-three": root / "three/MSQLoader.js"}
addons = root / "node_modules/three/examples/jsm"
missing = []
for js in root.rglob("*.js"):
    for spec in re.findall(r"""(?:^|\n)\s*(?:import|export)\b[^'"]*?from\s*['"]([^'"]+)['"]""", js.read_text()):
        if spec in maps:
            target = maps[spec]
        elif spec.startswith("three/addons/"):
            target = addons / spec[len("three/addons/"):]
        elif spec.startswith("."):
            target = (js.parent / spec).resolve()
        else:
            continue
        if not target.is_file():
            missing.append(f"{js.relative_to(root)}: {spec}")
print("\n".join(missing) or "every import resolves")
sys.exit(1 if missing else 0)
EOF
  log=$work/view.log
  "$prefix/bin/meshseq" view -i "$work/cmake/c.msq" --port 0 >"$log" 2>&1 &
  pid=$!
  for _ in $(seq 50); do
    grep -q "serving" "$log" && break
    sleep 0.1
  done
  url=$(sed -n 's/.*viewer at \(http[^?]*\)index.html.*/\1/p' "$log")
  served=$(sed -n 's/.* from \(.*\); Ctrl-C stops/\1/p' "$log")
  status=0
  if [ "$served" != "$viewer" ]; then
    echo "meshseq view serves $served, not $viewer" >&2
    status=1
  else
    "$python" - "$url" "$viewer" <<'EOF' || status=1
import sys, urllib.request
url, root = sys.argv[1], sys.argv[2]
for f in ["index.html", "viewer.js", "three/MSQLoader.js", "dist/msq_wasm.wasm", "dist/mt/msq_wasm_mt.mjs",
          "dist/mt/msq_wasm_mt.wasm", "node_modules/three/build/three.module.js"]:
    body = urllib.request.urlopen(url + f, timeout=10).read()
    assert body == open(f"{root}/{f}", "rb").read(), f
print("meshseq view: the installed viewer's files served")
EOF
  fi
  kill "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  [ "$status" = 0 ] || { cat "$log"; fail "meshseq view"; }
else
  echo "test_install: note: the viewer's built parts (web/dist, web/node_modules/three) were not there to install"
fi

if [ -n "${MESHSEQ_PYTHON_DIR:-}" ]; then
  step "the installed Python module"
  PYTHONPATH="$prefix/$MESHSEQ_PYTHON_DIR" "$python" -c "
import numpy as np, meshseq, sys
assert meshseq.__file__.startswith('$prefix'), meshseq.__file__
p = np.random.default_rng(1).normal(size=(16, 30, 3)).astype(np.float32)
q, _ = meshseq.decode(meshseq.encode(p, None, kg=2.0))
print('python: meshseq', meshseq.__version__, 'from', meshseq.__file__, 'KG', meshseq.kg_error(p, q))
assert 0 < meshseq.kg_error(p, q) < 2.1
" || fail "the installed Python module"
else
  echo "test_install: note: the Python module is not built"
fi
echo "test_install: passed"
