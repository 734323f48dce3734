#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# Every C++ source file of the project is as the tree's .clang-format lays
# it out (clang-format 14, Debian 12's). Names each file that is not, and
# how to fix it.
#   format_check.sh SOURCE_DIR CLANG_FORMAT
set -euo pipefail
root=${1:?usage: format_check.sh SOURCE_DIR CLANG_FORMAT}
tool=${2:?usage: format_check.sh SOURCE_DIR CLANG_FORMAT}
cd "$root"
[ -f .clang-format ] || { echo "no .clang-format in $root" >&2; exit 1; }
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files --cached --others --exclude-standard -- '*.cc' '*.h' '*.cpp' '*.hpp')
else
  mapfile -t files < <(find . \( -name .git -o -path './build*' \) -prune -o -type f \
                         \( -name '*.cc' -o -name '*.h' -o -name '*.cpp' -o -name '*.hpp' \) -print | sed 's|^\./||')
fi
bad=0
for f in "${files[@]}"; do
  [ -f "$f" ] || continue
  if ! "$tool" --style=file --dry-run --Werror "$f" >/dev/null 2>&1; then
    echo "not formatted: $f (run: $tool -i $f)" >&2
    bad=$((bad + 1))
  fi
done
echo "${#files[@]} files checked, $bad not formatted"
[ "$bad" -eq 0 ]
