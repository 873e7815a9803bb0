#!/usr/bin/env bash
# Installs the Debian packages meshseq needs that are missing (run as root).
# Build: compiler, CMake, GoogleTest, Google Benchmark, fmt, CLI11, JSON, glTF.
# Benchmarks and their test: Draco (the per-frame baseline), xz, zstd, gnuplot.
# RD benchmark (bench/rd): Eigen (the PCA baseline), python3 (its driver), GNU
# time (peak memory). gltfpack comes from npm when node and npm are present
# (optional: the benchmark says so when they are not).
# Fuzzing and the sanitizer suite (scripts/fuzz.sh, docs/ROBUSTNESS.md): clang
# and its runtime libraries (libFuzzer, ASan, UBSan). The format check
# (scripts/check_format.sh, a test): clang-format.
# Python module (python/) and its tests: python3-dev, pybind11 (python3-pybind11
# brings pybind11-dev), numpy, pytest. The examples' pkg-config build needs
# pkg-config (above).
# Web viewer: emscripten (the WASM decoder; Debian's 3.1.6, uses the
# machine's Node.js), chromium (the browser test); then `npm ci` in web/
# (three.js, playwright-core, gltf-validator, pinned by web/package-lock.json)
# when npm is there and web/node_modules is missing or older than the lock
# file.
# glTF basis (src/meshseq/basis, the glTF reader): libmeshoptimizer-dev
# (EXT_meshopt_compression), Eigen. Not installed here: blender (about 150
# packages, 90 MB, and python3-numpy), which the optional Blender import test
# uses where present (tools/blender/blender_test.sh).
set -euo pipefail
web_npm() {
  local web
  web="$(dirname "$0")/../web"
  if ! command -v npm >/dev/null; then
    echo "deps: npm not found: the web viewer's packages are not installed (web tests will skip)" >&2
    return 0
  fi
  if [ ! -f "$web/node_modules/.package-lock.json" ] || [ "$web/package-lock.json" -nt "$web/node_modules/.package-lock.json" ]; then
    echo "deps: npm ci in web/"
    (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
  fi
}
packages=(
  g++ cmake make pkg-config
  libgtest-dev libbenchmark-dev
  libfmt-dev libcli11-dev nlohmann-json3-dev libtinygltf-dev
  libdraco-dev draco
  xz-utils zstd gnuplot-nox time
  libeigen3-dev libmeshoptimizer-dev python3
  python3-dev python3-pybind11 pybind11-dev python3-numpy python3-pytest
  emscripten chromium
  clang libclang-rt-dev clang-format
)
# npm for web/: the machine's Node.js may bring its own (NodeSource's nodejs
# includes npm, and Debian's npm package would conflict with it).
command -v npm >/dev/null || packages+=(npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#packages[@]} packages present"
  web_npm
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "deps: missing packages: ${missing[*]}; run as root to install them" >&2
  exit 1
fi
echo "deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get install -y --no-install-recommends "${missing[@]}" || {
  apt-get update
  apt-get install -y --no-install-recommends "${missing[@]}"
}
web_npm
