#!/usr/bin/env bash
# Checks that every tracked C++ file is formatted with the repository's
# .clang-format (the test `clang_format` runs it). Lists the files that are
# not, with the command that formats them; exit 1 if there are any.
#
#   scripts/check_format.sh            # the whole tree (git ls-files)
#   scripts/check_format.sh FILE...    # only these
#
# The tree is formatted with Debian 12's clang-format 14 (scripts/deps.sh);
# other major versions format a few constructs differently, so a failure
# under another version names it. Exit 77 (ctest: skipped) when clang-format
# is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
clang_format=${CLANG_FORMAT:-clang-format}
if ! command -v "$clang_format" >/dev/null; then
  echo "check_format: $clang_format not found (scripts/deps.sh installs it): not checked" >&2
  exit 77
fi
if [ $# -gt 0 ]; then
  files=("$@")
elif git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files -- '*.cpp' '*.cc' '*.h' '*.hpp')
else
  # A source tree without git (an archive): the same folders by name.
  mapfile -t files < <(find src tools bench fuzz web testdata -path web/node_modules -prune -o \
    \( -name '*.cpp' -o -name '*.cc' -o -name '*.h' -o -name '*.hpp' \) -type f -print | sort)
fi
existing=()
for f in "${files[@]}"; do
  if [ -f "$f" ]; then existing+=("$f"); fi  # a file deleted in the work tree is not checked
done
if [ ${#existing[@]} -eq 0 ]; then
  echo "check_format: no C++ files to check" >&2
  exit 1
fi
# One clang-format process for all files; each unformatted place is a line
# "FILE:LINE:COL: error: code should be clang-formatted".
status=0
output=$("$clang_format" --style=file --dry-run --Werror "${existing[@]}" 2>&1) || status=$?
mapfile -t unformatted < <(sed -n 's/^\(.*\):[0-9]*:[0-9]*: error: code should be clang-formatted.*/\1/p' <<<"$output" |
  sort -u)
if [ "$status" -ne 0 ] && [ ${#unformatted[@]} -eq 0 ]; then
  echo "check_format: $clang_format failed:" >&2
  echo "$output" | head -20 >&2
  exit 1
fi
if [ ${#unformatted[@]} -eq 0 ]; then
  echo "check_format: ${#existing[@]} files formatted ($("$clang_format" --version | head -1))"
  exit 0
fi
echo "check_format: ${#unformatted[@]} of ${#existing[@]} files are not formatted with .clang-format:"
printf '  %s\n' "${unformatted[@]}"
echo "Fix: clang-format -i ${unformatted[*]}"
echo "(checked with $("$clang_format" --version | head -1); the tree is formatted with clang-format 14)"
exit 1
