#!/bin/bash
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# kill -9 of mcwd at every rename / unlink of each multi-part path, then a
# restart: nothing may be lost, duplicated, stranded in IN/.mcwd, or left
# as a temporary. strace injects SIGKILL at the N-th call of one syscall
# (N = 1, 2, ... until a run completes without being killed), for each of
# rename, renameat, renameat2, unlink, unlinkat; the restart runs without
# strace and must leave exactly the expected folders.
#   kill_trials.sh MCWD SAMPLE_DIR DATA_DIR [SCENARIO...]
# Scenarios: pc2 (NAME.pc2 + NAME.obj), delete (the same, --delete-source),
# objdir (OBJ frame folder + NAME.done), gltf (.gltf + .bin; needs
# DATA_DIR), quarantine (a bad NAME.pc2 + NAME.obj). Prints one line per
# trial and a table; exits 1 if any trial lost, duplicated, stranded or
# left anything, 77 (skip) without strace.
set -u
export LC_ALL=C
MCWD=$1 SAMPLES=$2 DATA=$3
shift 3
SCENARIOS=${*:-pc2 delete objdir gltf quarantine}
command -v strace > /dev/null || { echo "strace is not installed: skipped"; exit 77; }
command -v python3 > /dev/null || { echo "python3 is not installed: skipped"; exit 77; }
ROOT=$(mktemp -d /tmp/mcwd-kill-XXXXXX)
trap 'rm -rf "$ROOT"' EXIT
SYSCALLS="rename renameat renameat2 unlink unlinkat"

drop() {  # scenario IN
  local in=$2
  case $1 in
    pc2|delete) cp "$SAMPLES/fox.obj" "$in/fox.obj"; cp "$SAMPLES/fox.pc2" "$in/fox.pc2" ;;
    quarantine) cp "$SAMPLES/fox.obj" "$in/bad.obj"; echo "not a cache" > "$in/bad.pc2" ;;
    objdir)
      mkdir "$in/frames"
      for i in 0 1 2 3; do cp "$SAMPLES/fox.obj" "$in/frames/f000$i.obj"; done
      : > "$in/frames.done" ;;
    gltf)
      python3 - "$DATA/gltf/Fox.glb" "$in" <<'PY'
import json, struct, sys
b = open(sys.argv[1], 'rb').read()
n = struct.unpack('<I', b[12:16])[0]
j = json.loads(b[20:20 + n])
at = 20 + n
m = struct.unpack('<I', b[at:at + 4])[0]
j['buffers'][0]['uri'] = 'split.bin'
open(sys.argv[2] + '/split.bin', 'wb').write(b[at + 8:at + 8 + m])
open(sys.argv[2] + '/split.gltf', 'w').write(json.dumps(j))
PY
      ;;
  esac
}

# What the folders must hold at the end: "path" lines, sorted.
expected() {
  case $1 in
    pc2) printf '%s\n' done/fox.obj done/fox.pc2 out/fox.json out/fox.mcw ;;
    delete) printf '%s\n' out/fox.json out/fox.mcw ;;
    objdir) printf '%s\n' done/frames/f0000.obj done/frames/f0001.obj done/frames/f0002.obj done/frames/f0003.obj \
                          done/frames.done out/frames.json out/frames.mcw ;;
    gltf) printf '%s\n' done/split.bin done/split.gltf out/split.json out/split.mcw ;;
    quarantine) printf '%s\n' failed/bad.obj failed/bad.pc2 failed/bad.reason.json ;;
  esac
}

# Everything under the trial folder, as paths relative to it (IN's own
# entries as in/..., done/ and failed/ shortened), sorted.
actual() {
  local t=$1
  (cd "$t" && find in out -mindepth 1 \( -type f -o -type l -o -type p \) -printf '%p\n' 2>/dev/null; \
   cd "$t" && find in/.mcwd -mindepth 1 -printf '%p\n' 2>/dev/null) |
    sed -e 's|^in/done/|done/|' -e 's|^in/failed/|failed/|' | sort -u
}

args() {  # scenario IN OUT
  local a=(watch "$2" --out "$3" --kg 1 --threads 1 --stable-seconds 0.1 --rescan-seconds 0.2 --once)
  [ "$1" = delete ] && a+=(--delete-source)
  echo "${a[@]}"
}

TABLE=""
BAD=0
for sc in $SCENARIOS; do
  if [ "$sc" = gltf ] && [ ! -f "$DATA/gltf/Fox.glb" ]; then
    echo "gltf: $DATA/gltf/Fox.glb missing: skipped"
    continue
  fi
  for call in $SYSCALLS; do
    n=1
    while :; do
      t="$ROOT/$sc-$call-$n"
      mkdir -p "$t/in" "$t/out"
      drop "$sc" "$t/in"
      # shellcheck disable=SC2046
      { timeout 60 strace -f -qq -o /dev/null -e trace="$call" -e inject="$call":signal=KILL:when="$n" \
          "$MCWD" $(args "$sc" "$t/in" "$t/out") 2> "$t/run1.log"; } 2> /dev/null
      killed=1
      grep -q ' stopped ' "$t/run1.log" && killed=0
      # The restart: recovery, then whatever is pending.
      timeout 60 "$MCWD" $(args "$sc" "$t/in" "$t/out") 2> "$t/run2.log"
      rc2=$?
      act=$(actual "$t")
      exp=$(expected "$sc" | sort)
      missing=$(comm -23 <(echo "$exp") <(echo "$act") | grep -c . || true)
      extra=$(comm -13 <(echo "$exp") <(echo "$act") | grep .)
      temp='\.tmp-|\.reserved$|\.journal'
      stranded=$(printf '%s\n' "$extra" | grep -c '^in/\.mcwd/')
      leftovers=$(printf '%s\n' "$extra" | grep . | grep -v '^in/\.mcwd/' | grep -cE "$temp")
      pending=$(printf '%s\n' "$extra" | grep . | grep -v '^in/\.mcwd/' | grep -E '^in/' | grep -cvE "$temp")
      dup=$(printf '%s\n' "$extra" | grep . | grep -vE '^in/' | grep -cvE "$temp")
      lost=$missing
      [ "$rc2" -ne 0 ] && echo "  (restart exited $rc2)"
      line=$(printf '%-10s %-10s %3d %-7s %5d %5d %5d %5d %5d' "$sc" "$call" "$n" \
        "$([ $killed = 1 ] && echo killed || echo ran)" "$lost" "$dup" "$stranded" "$pending" "$leftovers")
      echo "$line"
      if [ $((lost + dup + stranded + pending + leftovers)) -gt 0 ] || [ "$rc2" -ne 0 ]; then
        BAD=1
        echo "    expected: $(echo $exp)"
        echo "    found:    $(echo $act)"
        cp -r "$t" "/tmp/mcwd-kill-failed-$sc-$call-$n" 2>/dev/null
      fi
      TABLE+="$line"$'\n'
      rm -rf "$t"
      [ $killed = 0 ] && break
      n=$((n + 1))
      [ $n -gt 200 ] && { echo "$sc $call: still killed at N=200"; BAD=1; break; }
    done
  done
done
echo
echo "path       syscall      N outcome  lost   dup strand pend  left"
printf '%s' "$TABLE"
# Totals per path: trials that killed mcwd, and the sums.
echo
echo "$TABLE" | awk 'NF { k[$1] += ($4 == "killed"); n[$1]++; l[$1] += $5; d[$1] += $6; s[$1] += $7; p[$1] += $8; o[$1] += $9 }
  END { printf "%-10s %6s %6s %5s %5s %6s %5s %5s\n", "path", "trials", "kills", "lost", "dup", "strand", "pend", "left";
        for (x in n) printf "%-10s %6d %6d %5d %5d %6d %5d %5d\n", x, n[x], k[x], l[x], d[x], s[x], p[x], o[x] }'
exit $BAD
