#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# Every source file of the project carries an SPDX licence header, and the
# licence it names is the LICENSE file at the top of the tree.
#   spdx_check.sh SOURCE_DIR
set -euo pipefail
root=${1:?usage: spdx_check.sh SOURCE_DIR}
cd "$root"
grep -q 'Apache License' LICENSE && grep -q 'Version 2.0, January 2004' LICENSE || {
  echo "LICENSE is not the Apache-2.0 text" >&2; exit 1; }
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files --cached --others --exclude-standard)
else
  # No git here (a tarball, a root without it): every file but git's own and
  # the build folders.
  mapfile -t files < <(find . \( -name .git -o -path './build*' \) -prune -o -type f -print | sed 's|^\./||')
fi
missing=0 checked=0
for f in "${files[@]}"; do
  case "$f" in
    tests/fuzz/corpus/*|tests/data/*|tests/golden/*|bench/results/*|*.md|LICENSE|*.png|*.dat|*.csv|*.json) continue ;;
  esac
  [ -f "$f" ] || continue
  base=${f##*/}
  case "$base" in
    *.cc|*.h|*.cl|*.in|*.py|*.sh|*.yaml|*.toml|*.service|*.conf|*.cmake|*.1|*.8|*.pc.in|CMakeLists.txt) ;;
    *) [ "$(head -c 2 "$f")" = '#!' ] || continue ;;   # scripts without an extension
  esac
  checked=$((checked + 1))
  # (no pipe into grep -q: under pipefail an early exit of grep fails head)
  if ! grep -q 'SPDX-License-Identifier: Apache-2.0' < <(head -n 5 "$f"); then
    echo "no SPDX-License-Identifier in the first lines of $f" >&2
    missing=$((missing + 1))
  fi
done
echo "$checked source files checked, $missing without an SPDX header"
[ "$checked" -gt 100 ] || { echo "too few files found under $root" >&2; exit 1; }
[ "$missing" -eq 0 ]
