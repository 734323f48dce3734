#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# The --bpvf sweep of issue #19: for each rate asked, the rate got, its KG,
# the warning if any, the encode's CPU seconds (user + system: the machine
# is shared, wall time is not comparable), then a --kg encode at the KG got
# (its CPU seconds and rate) and the ratio of the two times (the bound is
# "at most twice a --kg encode at the same rate"). Sequences: .pc2 files
# with their .obj beside them; `travel:NAME.pc2` makes a travelling copy
# first (x moved by twice the box's largest side more each frame: the box
# grows far past the shape). MCW_ARGS: more encode options for both
# encodes, e.g. "--threads 1".
#   bench/bpvf_sweep.sh build/mcw ../shared/data/cow.pc2 travel:../shared/data/cow.pc2
set -euo pipefail
MCW=$1
shift
RATES=${RATES:-"0.05 0.1 0.25 0.5 1 2 4 8 12 20 28 lossless"}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

travelling() {  # SRC.pc2 -> $TMP/NAME-travel.pc2 (+ .obj)
  local src=$1 name
  name=$(basename "${src%.pc2}")
  python3 - "$src" "$TMP/$name-travel.pc2" <<'EOF'
import array, struct, sys
b = open(sys.argv[1], 'rb').read()
_, V, _, _, F = struct.unpack('<iiffi', b[12:32])
a = array.array('f')
a.frombytes(b[32:32 + V * F * 12])
extent = max(max(a[c::3]) - min(a[c::3]) for c in range(3))
for f in range(F):
    for v in range(V):
        a[f * V * 3 + 3 * v] += 2 * extent * f
open(sys.argv[2], 'wb').write(b[:32] + a.tobytes())
EOF
  cp "${src%.pc2}.obj" "$TMP/$name-travel.obj"
  echo "$TMP/$name-travel.pc2"
}

read -r -a extra <<< "${MCW_ARGS:-}"
# cpu_seconds CMD...: runs CMD, its stdout to stdout, its CPU seconds to $TMP/cpu.
cpu_seconds() {
  /usr/bin/time -o "$TMP/time" -f '%U %S' "$@"
  awk '{printf "%.2f", $1 + $2}' "$TMP/time" > "$TMP/cpu"
}

field() { python3 -c 'import json,sys; d=json.load(sys.stdin); print(eval(sys.argv[1]))' "$1"; }

for seq in "$@"; do
  if [[ $seq == travel:* ]]; then seq=$(travelling "${seq#travel:}"); fi
  mesh=${seq%.pc2}.obj
  echo "== $(basename "$seq")"
  echo "asked got kg_percent warning cpu_s | kg_cpu_s kg_bpvf ratio"
  for r in $RATES; do
    if [ "$r" = lossless ]; then args=(--lossless); else args=(--bpvf "$r"); fi
    j=$(cpu_seconds "$MCW" encode "$seq" --mesh "$mesh" -o "$TMP/o.mcw" --force "${args[@]}" \
      ${extra[@]+"${extra[@]}"} --json 2>/dev/null)
    t=$(cat "$TMP/cpu")
    got=$(echo "$j" | field '"%.4g %.4g %s" % (d["bpvf"], d["kg_percent"], "W" if d["warnings"] else "-")')
    kg=$(echo "$got" | cut -d' ' -f2)
    line="$r $got $t"
    if [ "$r" != lossless ] && python3 -c "import sys; sys.exit(not (0 < $kg <= 100))"; then
      k=$(cpu_seconds "$MCW" encode "$seq" --mesh "$mesh" -o "$TMP/o.mcw" --force --kg "$kg" \
        ${extra[@]+"${extra[@]}"} --json 2>/dev/null | field '"%.4g" % d["bpvf"]')
      tk=$(cat "$TMP/cpu")
      line="$line | $tk $k $(python3 -c "print('%.1f' % ($t / max($tk, 0.01)))")"
    fi
    echo "$line"
  done
done
