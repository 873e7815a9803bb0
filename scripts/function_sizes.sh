#!/usr/bin/env bash
# Lists the longest functions (lines of the definition, from its name to the
# closing brace, comments and blank lines included), to check the rule "no
# function longer than about 150 lines" (README.md, "Contributing").
#
#   scripts/function_sizes.sh [--top N] [--max L] [--jobs J] [--no-tests] [PATH...]
#
# PATHs are folders or files of the repository (default: src tools). Every
# translation unit under them is parsed by clang-tidy's
# readability-function-size with a line threshold of 0, so that it reports
# every function with its length; headers under the PATHs are reported
# through the files that include them (each function once). Lambdas are
# counted inside their function and also on their own (as operator()).
# --top N     print the N longest (default 20)
# --max L     exit 1 when a function is longer than L lines
# --no-tests  leave out *_test.cpp (GoogleTest bodies)
# --jobs J    clang-tidy processes (default: the number of cores)
# The compile database comes from a configure-only build in build-tidy/
# (MESHSEQ_BUILD_TIDY_DIR) with precompiled headers off (clang cannot read
# g++'s). A full run parses about 90 files: a few minutes of CPU.
set -euo pipefail
cd "$(dirname "$0")/.."
top=20
max=
jobs=$(nproc)
tests=1
paths=()
while [ $# -gt 0 ]; do
  case "$1" in
    --top) top=$2; shift 2 ;;
    --max) max=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --no-tests) tests=0; shift ;;
    -h|--help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "function_sizes: unknown option $1" >&2; exit 2 ;;
    *) paths+=("${1%/}"); shift ;;
  esac
done
[ ${#paths[@]} -gt 0 ] || paths=(src tools)
command -v clang-tidy >/dev/null || { echo "function_sizes: clang-tidy not found (apt-get install clang-tidy)" >&2; exit 1; }

root=$(pwd)
build=${MESHSEQ_BUILD_TIDY_DIR:-build-tidy}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DMESHSEQ_PCH=OFF -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >/dev/null

# The translation units under the paths, and a header filter for the paths.
mapfile -t units < <(python3 - "$build/compile_commands.json" "$root" "$tests" "${paths[@]}" <<'EOF'
import json, os, sys
db, root, tests, paths = sys.argv[1], sys.argv[2], sys.argv[3] == "1", sys.argv[4:]
seen = set()
for entry in json.load(open(db)):
    f = os.path.relpath(os.path.join(entry["directory"], entry["file"]), root)
    if f in seen or not any(f == p or f.startswith(p + "/") for p in paths):
        continue
    if not tests and f.endswith("_test.cpp"):
        continue
    seen.add(f)
    print(f)
EOF
)
[ ${#units[@]} -gt 0 ] || { echo "function_sizes: no translation unit under ${paths[*]}" >&2; exit 1; }
filter="^$root/($(IFS='|'; echo "${paths[*]}"))(/|$)"

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
printf '%s\n' "${units[@]}" | nice xargs -P "$jobs" -I{} sh -c \
  'clang-tidy -p "$0" --quiet -checks="-*,readability-function-size" \
     -config="{CheckOptions: [{key: readability-function-size.LineThreshold, value: 0}]}" \
     -header-filter="$1" "$2" >"$3/$(echo "$2" | tr / _).txt" 2>/dev/null || true' \
  "$build" "$filter" {} "$out"

# "FILE:LINE:COL: warning: function 'NAME' exceeds ..." then
# "FILE:LINE:COL: note: N lines including whitespace and comments".
cat "$out"/*.txt | python3 -c '
import re, sys
root, top, max_lines, tests = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4] == "1"
warn = re.compile(r"^(.*?):(\d+):\d+: warning: function \x27(.*)\x27 exceeds")
note = re.compile(r"^(.*?):(\d+):\d+: note: (\d+) lines including")
sizes, name = {}, None
for line in sys.stdin:
    m = warn.match(line)
    if m:
        name = (m.group(1), int(m.group(2)), m.group(3))
        continue
    m = note.match(line)
    if m and name and (m.group(1), int(m.group(2))) == name[:2]:
        path = name[0][len(root) + 1:] if name[0].startswith(root + "/") else name[0]
        if tests or not path.endswith("_test.cpp"):
            sizes[(path, name[1], name[2])] = int(m.group(3))
        name = None
ranked = sorted(sizes.items(), key=lambda kv: (-kv[1], kv[0]))
print(f"{len(ranked)} functions; the {min(top, len(ranked))} longest (lines, place, name):")
for (path, line, fn), n in ranked[:top]:
    print(f"{n:6d}  {path}:{line}  {fn}")
if max_lines:
    over = [kv for kv in ranked if kv[1] > int(max_lines)]
    if over:
        print(f"function_sizes: {len(over)} functions longer than {max_lines} lines", file=sys.stderr)
        sys.exit(1)
' "$root" "$top" "$max" "$tests"
