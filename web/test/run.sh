#!/usr/bin/env bash
# Runs one step of the web tests (web/CMakeLists.txt registers them with
# ctest). Exit 77 means skipped (ctest SKIP_RETURN_CODE), with the reason on
# stdout. Environment: MESHSEQ_BINARY, MESHSEQ_DATA_DIR, MESHSEQ_WEB_TEST_DIR,
# optionally MESHSEQ_CHROMIUM (default /usr/bin/chromium).
#   run.sh prepare   encode the test files (generated sample, chicken)
#   run.sh node      the WASM decoder against the native one (Node)
#   run.sh browser   the viewer in headless Chromium (playwright-core)
#   run.sh player    the three.js loader's player (three/MSQPlayer.js) in Node
#   run.sh loader    the three.js loader's example page in headless Chromium
set -euo pipefail
web=$(cd "$(dirname "$0")/.." && pwd)
step=${1:?usage: run.sh prepare|node|browser|player|loader}
skip() {
  echo "SKIPPED: $*"
  exit 77
}
[ -x "${MESHSEQ_BINARY:-}" ] || skip "the meshseq binary is not built (${MESHSEQ_BINARY:-MESHSEQ_BINARY unset})"
command -v node >/dev/null || skip "node not found (apt-get install nodejs; scripts/deps.sh installs it)"
[ -f "$web/dist/msq_wasm.wasm" ] || skip "the WASM decoder is not built (web/dist/msq_wasm.wasm): \
install emscripten (scripts/deps.sh) and rebuild (scripts/build.sh or scripts/build_wasm.sh)"
case $step in
  prepare) exec "$web/test/prepare.sh" ;;
  # Emscripten 3.1.6's glue under Node 20 wants --no-experimental-fetch; our
  # module hands it the binary, but keep the documented setting.
  node) exec node --no-experimental-fetch --test "$web/test/wasm_decoder.test.mjs" "$web/test/reference.test.mjs" ;;
  player)
    [ -d "$web/node_modules/three" ] || skip "three is not installed in web/node_modules (scripts/deps.sh runs npm ci in web/)"
    exec node --no-experimental-fetch --test "$web/test/player.test.mjs"
    ;;
  browser | loader)
    [ -d "$web/node_modules/three" ] && [ -d "$web/node_modules/playwright-core" ] ||
      skip "three / playwright-core are not installed in web/node_modules (scripts/deps.sh runs npm ci in web/)"
    chromium=${MESHSEQ_CHROMIUM:-/usr/bin/chromium}
    [ -x "$chromium" ] || skip "chromium not found at $chromium (apt-get install chromium; scripts/deps.sh installs it)"
    exec node --test "$web/test/$step.test.mjs"
    ;;
  *) echo "run.sh: unknown step $step" >&2; exit 2 ;;
esac
