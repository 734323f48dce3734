#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# The measurement of the codec-part-1 issue: total bpvf on cow, horse-gallop
# and samba at --kg 0.5 and 0.1, with and without geometry compensation, for
# lifting (2,0) and (4,2) and GOF 8, 16, 64, for the paper's coefficient
# coder (--predictor none) and mcw's default (--predictor spatial).
# Prints a Markdown table. Usage: bench/paper_sweep.sh [DATA_DIR] > table.md
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
data=${1:-$root/../shared/data}
mcw=$root/build/mcw
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "| sequence | KG % | predictor | lifting | GOF | bpvf, compensation off | bpvf, compensation on | on/off |"
echo "|---|---|---|---|---|---|---|---|"
for seq in cow horse-gallop samba; do
  for kg in 0.5 0.1; do
    for pred in none spatial; do
      for lift in 2,0 4,2; do
        for gof in 8 16 64; do
          row=()
          for comp in off on; do
            "$mcw" encode "$data/$seq.pc2" -o "$tmp/x.mcw" --force --json --kg "$kg" --predictor "$pred" \
              --lifting "$lift" --gof "$gof" --compensation "$comp" >"$tmp/j"
            row+=("$(sed -E 's/.*"bpvf":([0-9.e+-]+).*/\1/' "$tmp/j")")
          done
          ratio=$(awk -v a="${row[0]}" -v b="${row[1]}" 'BEGIN { printf "%.3f", b / a }')
          printf "| %s | %s | %s | (%s) | %s | %.3f | %.3f | %s |\n" "$seq" "$kg" "$pred" "$lift" "$gof" "${row[0]}" "${row[1]}" "$ratio"
        done
      done
    done
  done
done
