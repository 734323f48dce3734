#!/bin/sh
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# Runs the spec decoder on every golden file listed in checksums.txt
# ("NAME VERTICES FRAMES FNV1A64 ..."; # starts a comment) and compares
# "VERTICES FRAMES FNV1A64". Fails on any difference or if fewer than 8
# files were checked.
# Usage: check_golden.sh SPEC_DECODER GOLDEN_DIR
set -u
decoder=$1
dir=$2
list=$dir/checksums.txt
[ -r "$list" ] || { echo "no $list"; exit 1; }
checked=0
failed=0
while read -r name v f hash rest; do
  case $name in ''|'#'*) continue ;; esac
  want="$v $f $hash"
  got=$("$decoder" "$dir/$name.mcw" 2>&1)
  rc=$?
  checked=$((checked + 1))
  if [ $rc -eq 0 ] && [ "$got" = "$want" ]; then
    echo "ok   $name: $got"
  else
    echo "FAIL $name: want $want, got $got (exit $rc)"
    failed=$((failed + 1))
  fi
done < "$list"
echo "$checked golden files checked, $failed differ"
[ $failed -eq 0 ] || exit 1
[ $checked -ge 8 ] || { echo "fewer than 8 golden files checked"; exit 1; }
exit 0
