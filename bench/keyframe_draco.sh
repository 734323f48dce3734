#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# A key frame against Draco (issue #19): the first frame of each sequence
# coded by Draco (libdraco, speed 0, 8..14-bit positions: `mcw_baselines
# --frames 1`), then by mcw at --kg equal to the KG each Draco setting got.
# Prints a markdown row per sequence and setting: Draco's bytes and KG, then
# mcw's KG, key frame, connectivity and whole-file bytes (`parts` of --json).
# Draco's bytes are its whole file (connectivity included); the key frame is
# mcw's positions alone, so `key+conn` is the figure to set against Draco's.
#   bench/keyframe_draco.sh build/mcw build/bench/mcw_baselines ../shared/data/*.pc2
set -euo pipefail
MCW=$1
BASELINES=$2
shift 2
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

first_frame() {  # SRC.pc2 -> $TMP/NAME.pc2 (+ .obj): its first frame alone
  local src=$1 name
  name=$(basename "${src%.pc2}")
  python3 - "$src" "$TMP/$name.pc2" <<'EOF'
import struct, sys
data = open(sys.argv[1], 'rb').read()
head = bytearray(data[:32])  # PC2: the frame count is the int at byte 28
vertices = struct.unpack_from('<i', head, 16)[0]
struct.pack_into('<i', head, 28, 1)
open(sys.argv[2], 'wb').write(bytes(head) + data[32:32 + 12 * vertices])
EOF
  cp "${src%.pc2}.obj" "$TMP/$name.obj"
  echo "$TMP/$name.pc2"
}

echo "| sequence | Draco setting | Draco bytes | Draco KG % | mcw KG % | mcw key | mcw conn | mcw key+conn | mcw file | Draco / key+conn |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for src in "$@"; do
  one=$(first_frame "$src")
  "$BASELINES" "$one" --only draco --frames 1 --speed 0 | tail -n +2 |
    while IFS=, read -r seq _ setting bytes _ kg _; do
      json=$("$MCW" encode "$one" --kg "$kg" --json --force -o "$TMP/out.mcw")
      python3 - "$seq" "$setting" "$bytes" "$kg" "$json" <<'EOF'
import json, sys
seq, setting, draco, kg, js = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
d = json.loads(js)
p = d['parts']
kc = p['key_frames'] + p['connectivity']
print(f"| {seq} | {setting} | {draco} | {kg:.4f} | {d['kg_percent']:.4f} | {p['key_frames']} | "
      f"{p['connectivity']} | {kc} | {d['bytes']} | {draco / kc:.2f} |")
EOF
    done
done
