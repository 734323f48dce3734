#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# Runs service/deploy/slurm-array.sh for real: starts munged, slurmctld and
# slurmd (one node, ports picked free at run time, everything under one temp
# folder), submits the script as a 3-task array over 5 copies of the fox
# sample, and checks that
#   - every input is archived exactly once, each archive decodes (mcw decode),
#   - the tasks' shards are disjoint and together cover the list,
#   - each task got --threads SLURM_CPUS_PER_TASK,
#   - a task whose mcw exits 75 is requeued and then finishes its shard
#     (a wrapper on PATH fails the first call of every task with 75),
#   - a resubmission skips every input and leaves the archives untouched,
#   - a bad input ends its task with 65 and is not requeued,
#   - 75 is requeued at most MCW_MAX_REQUEUE times, and not after scancel.
#
#   tests/deploy/slurm_test.sh MCW_BINARY [SOURCE_DIR]
#
# Exit 0: passed; 1: failed; 77: skipped (not root, or slurm-wlm / munge /
# python3 missing). Needs no systemd; cleans up after itself on any exit.
set -euo pipefail

skip() {
  echo "SKIP: $*"
  exit 77
}
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
say() { printf '== [%3ds] %s\n' "$SECONDS" "$*"; }

[ $# -ge 1 ] || {
  echo "usage: $0 MCW_BINARY [SOURCE_DIR]" >&2
  exit 2
}
mcw_real=$(realpath "$1")
src=$(realpath "${2:-$(dirname "$0")/../..}")
script=$src/service/deploy/slurm-array.sh
[ -x "$mcw_real" ] || fail "no mcw binary at $1"
[ -f "$script" ] || fail "no $script"

PATH=$PATH:/usr/local/sbin:/usr/sbin:/sbin
[ "$(id -u)" -eq 0 ] || skip "needs root (slurmctld, slurmd and munged run as root here)"
for b in munged munge slurmctld slurmd sbatch squeue sinfo scontrol scancel python3; do
  command -v "$b" >/dev/null || skip "$b not found (install slurm-wlm munge python3)"
done

tmp=$(mktemp -d "${TMPDIR:-/tmp}/mcw-slurm.XXXXXX")
chmod 755 "$tmp" # munged wants its socket's folders open to all
pids=()
submitted=0

# Everything this test starts has SLURM_CONF=$tmp/slurm.conf in its initial
# environment (the daemons, slurmstepd, the jobs' processes): cleanup ends
# any of them still alive by that mark, never by name.
marked_pids() {
  local p
  for p in /proc/[0-9]*; do
    p=${p#/proc/}
    [ "$p" != $$ ] || continue
    tr '\0' '\n' 2>/dev/null <"/proc/$p/environ" | grep -qxF "SLURM_CONF=$tmp/slurm.conf" && echo "$p"
  done
  return 0
}

cleanup() {
  local rc=$? p f _ left
  trap - EXIT INT TERM
  set +e
  if [ $rc -ne 0 ] && [ $rc -ne 77 ]; then
    for f in "$tmp"/log/*.log "$tmp"/work/*.log; do
      [ -f "$f" ] || continue
      echo "---- tail of $f" >&2
      tail -n 25 "$f" >&2
    done
  fi
  if [ "$submitted" -eq 1 ]; then
    timeout 10 scancel --quiet --user=root >/dev/null 2>&1
    for _ in $(seq 1 20); do
      [ -z "$(timeout 5 squeue -h -o %i 2>/dev/null)" ] && break
      sleep 0.5
    done
  fi
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  for _ in $(seq 1 50); do
    left=0
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && left=1; done
    [ $left -eq 0 ] && break
    sleep 0.1
  done
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  left=$(marked_pids)
  if [ -n "$left" ]; then
    echo "cleanup: ending leftover processes $left" >&2
    # shellcheck disable=SC2086 # a list of pids
    kill -9 $left 2>/dev/null
  fi
  wait 2>/dev/null
  rm -rf "$tmp"
  exit $rc
}
trap cleanup EXIT
trap 'exit 1' INT TERM

# Every wait below ends by this deadline, so that the cleanup runs well
# inside ctest's TIMEOUT (300 s); a normal run takes about 30 s.
deadline=$((SECONDS + 220))
# budget MAX: seconds the next wait may take (MAX at most).
budget() {
  local left=$((deadline - SECONDS))
  [ $left -gt 0 ] || fail "out of time (the whole test may take 220 s)"
  echo $((left < $1 ? left : $1))
}

# poll SECONDS COMMAND...: runs COMMAND every 0.2 s until it succeeds (0) or
# SECONDS have passed (1).
poll() {
  local end
  end=$((SECONDS + $(budget "$1")))
  shift
  while [ $SECONDS -lt $end ]; do
    "$@" >/dev/null 2>&1 && return 0
    sleep 0.2
  done
  return 1
}
# wait_for SECONDS WHAT COMMAND...: poll, or fail.
wait_for() {
  local secs=$1 what=$2
  shift 2
  poll "$secs" "$@" || fail "timed out after ${secs}s waiting for $what"
}

mkdir -p "$tmp"/{munge,sock,state,spool,run,log,in,out,work,bin,calls,check}

# mcw itself first, outside Slurm, so that its own failure reads as such.
cp "$src/tests/data/fox.pc2" "$src/tests/data/fox.obj" "$tmp/check/"
"$mcw_real" batch --quiet --out "$tmp/check" "$tmp/check/fox.pc2" >"$tmp/check/log" 2>&1 || {
  cat "$tmp/check/log" >&2
  fail "$mcw_real cannot encode the sample by itself (before any Slurm part)"
}
chmod 700 "$tmp/munge"

# --- munged with its own key and socket -----------------------------------
sock=$tmp/sock/munge.sock
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
munged --foreground --key-file="$tmp/munge/munge.key" --socket="$sock" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/log/munged.log" \
  --seed-file="$tmp/munge/munged.seed" >>"$tmp/log/munged.log" 2>&1 &
pids+=($!)
wait_for 10 "munged's socket" test -S "$sock"
munge -n -S "$sock" | unmunge -S "$sock" >/dev/null || fail "munge credential round trip failed"

# --- slurm.conf: one node, free ports -------------------------------------
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket(socket.AF_INET, socket.SOCK_STREAM) for _ in range(2)]
for x in s:
    x.bind(("", 0))
print(*(x.getsockname()[1] for x in s))')
host=$(uname -n)
host=${host%%.*}
export SLURM_CONF=$tmp/slurm.conf
# config_overrides: the node has the CPUs and memory the script asks for
# (3 tasks x 8 CPUs, 8G), whatever this machine has; nothing enforces them.
# cred_expire=5: a requeued job waits cred_expire + 1 s (120 s by default).
# MinJobAge=17: sbatch --wait polls every min(MinJobAge / 2, 32) s after the
# first 2 + 8 s; finished jobs stay listed (scontrol) at least that long.
cat >"$SLURM_CONF" <<EOF
ClusterName=mcwtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock,cred_expire=5
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
JobContainerType=job_container/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/builtin
SchedulerParameters=sched_interval=1
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
ReturnToService=2
MailProg=/bin/true
KillWait=5
MinJobAge=17
TmpFS=$tmp
NodeName=mcwnode NodeHostname=$host NodeAddr=127.0.0.1 CPUs=24 RealMemory=32768 State=UNKNOWN
PartitionName=mcw Nodes=mcwnode Default=YES MaxTime=INFINITE State=UP
EOF

say "starting slurmctld (port $ctld_port) and slurmd (port $slurmd_port) on $host"
slurmctld -D >>"$tmp/log/slurmctld.out" 2>&1 &
pids+=($!)
wait_for 20 "slurmctld to answer" scontrol ping
slurmd -D -N mcwnode >>"$tmp/log/slurmd.out" 2>&1 &
pids+=($!)
node_idle() { [ "$(sinfo -h -n mcwnode -o %t)" = idle ]; }
wait_for 30 "node mcwnode to come up idle" node_idle

# --- inputs, and an mcw wrapper on PATH that can fail as a test asks --------
names=(anna bert carl dora emil)
list=$tmp/inputs.txt
: >"$list"
for n in "${names[@]}"; do
  cp "$src/tests/data/fox.pc2" "$tmp/in/$n.pc2"
  cp "$src/tests/data/fox.obj" "$tmp/in/$n.obj"
  echo "$tmp/in/$n.pc2" >>"$list"
done
cat >"$tmp/bin/mcw" <<EOF
#!/usr/bin/env bash
# Written by slurm_test.sh: logs each call, then as MCW_TEST_MODE says:
#   fail-first   the first call of each array task exits 75, later ones run mcw
#   fail-always  every call exits 75
#   hang         waits (for scancel); exits 75 on SIGTERM, as mcw does
#   (unset)      runs mcw
key=\${SLURM_ARRAY_JOB_ID:-none}_\${SLURM_ARRAY_TASK_ID:-none}
echo "restart=\${SLURM_RESTART_COUNT:-0} at=\$(date +%T) cpus=\${SLURM_CPUS_PER_TASK:-} args=\$*" >>"$tmp/calls/\$key.log"
case "\${MCW_TEST_MODE:-}" in
  fail-first)
    if [ ! -e "$tmp/calls/\$key.failed" ]; then
      : >"$tmp/calls/\$key.failed"
      echo "fake mcw: exit 75 on the first call of task \$key" >&2
      exit 75
    fi ;;
  fail-always)
    echo "fake mcw: exit 75" >&2
    exit 75 ;;
  hang)
    trap 'echo "fake mcw: SIGTERM, exit 75" >&2; exit 75' TERM
    : >"$tmp/calls/\$key.running"
    sleep 60 &
    wait
    exit 75 ;;
esac
exec "$mcw_real" "\$@"
EOF
chmod +x "$tmp/bin/mcw"
export PATH=$tmp/bin:$PATH
cd "$tmp/work"

# submit ARRAY LIST: sbatch --wait; sets job and rc.
submit() {
  local array=$1 lst=$2 outp secs
  secs=$(budget 90)
  submitted=1
  rc=0
  outp=$(timeout "$secs" sbatch --wait --parsable --array="$array" "$script" "$lst" "$tmp/out" 2>&1) || rc=$?
  [ $rc -ne 124 ] || fail "sbatch --wait did not return within $secs s: $outp"
  job=$(printf '%s\n' "$outp" | grep -Eo '^[0-9]+' | head -n 1)
  [ -n "$job" ] || fail "sbatch gave no job id: $outp"
}

# reports JOB TASKS EXPECTED_STATUS: the tasks' reports cover the list
# disjointly, every line has the expected status.
check_reports() {
  python3 - "$tmp/out" "$1" "$2" "$3" "$list" <<'EOF'
import json, sys, os
out, job, tasks, want, lst = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5]
inputs = [l.strip() for l in open(lst) if l.strip()]
seen = {}
for t in range(tasks):
    path = os.path.join(out, f"report-{job}-{t}.jsonl")
    if not os.path.exists(path):
        sys.exit(f"no report {path}")
    rows = [json.loads(l) for l in open(path) if l.strip()]
    if not rows:
        sys.exit(f"task {t}: empty report")
    names = [r["input"] for r in rows]
    print(f"   task {t}: {' '.join(sorted(os.path.basename(n) for n in names))}"
          f" ({', '.join(sorted(set(r['status'] for r in rows)))})")
    for r in rows:
        if r["status"] != want:
            sys.exit(f"task {t}: {r['input']} is {r['status']}, want {want}")
        if r["input"] in seen:
            sys.exit(f"{r['input']} in the reports of tasks {seen[r['input']]} and {t}")
        seen[r["input"]] = t
if sorted(seen) != sorted(inputs):
    sys.exit(f"reports cover {sorted(seen)}, the list is {sorted(inputs)}")
EOF
}

# job_field JOB FIELD: "FIELD=value" from scontrol show job.
job_field() {
  scontrol show job "$1" 2>/dev/null | tr ' ' '\n' | grep -m1 "^$2=" || echo "$2=?"
}

snapshot() {
  local n
  for n in "${names[@]}"; do
    stat -c '%n %s %y' "$tmp/out/$n.mcw"
    sha256sum "$tmp/out/$n.mcw"
  done
}

# --- 1: first run, every task fails once with 75 and is requeued -----------
say "sbatch --wait --array=0-2 slurm-array.sh (first call of every task exits 75)"
MCW_TEST_MODE=fail-first submit 0-2 "$list"
say "array job $job: sbatch exit $rc"
[ $rc -eq 0 ] || fail "first array job $job: sbatch --wait exit $rc, want 0"
for t in 0 1 2; do
  calls=$tmp/calls/${job}_$t.log
  [ -f "$calls" ] || fail "task $t never called mcw"
  sed "s|$tmp|TMP|g; s/^/   task $t: /" "$calls"
  [ "$(wc -l <"$calls")" -eq 2 ] || fail "task $t called mcw $(wc -l <"$calls") times, want 2 (75, then the requeued run)"
  first=$(sed -n 1p "$calls")
  second=$(sed -n 2p "$calls")
  [[ $first == "restart=0 "* ]] || fail "task $t: first call not in the first run"
  [[ $second == "restart=1 "* ]] || fail "task $t: second call not in a requeued run (SLURM_RESTART_COUNT 1)"
  [[ $second == *" --threads 8 "* ]] || fail "task $t: mcw not given --threads 8 (SLURM_CPUS_PER_TASK)"
  # Only this task: the array's id would requeue every task.
  grep -q "requeueing job ${job}_$t " "mcw-${job}_$t.log" ||
    fail "task $t: the script did not requeue ${job}_$t (mcw-${job}_$t.log)"
  restarts=$(job_field "${job}_$t" Restarts)
  state=$(job_field "${job}_$t" JobState)
  echo "   task $t: $state $restarts"
  [ "$restarts" = Restarts=1 ] || fail "task $t: $restarts, want Restarts=1"
  [ "$state" = JobState=COMPLETED ] || fail "task $t: $state, want COMPLETED"
done
grep -v '^TBB Warning\|^$' "mcw-${job}_1.log" | sed "s|$tmp|TMP|g; s/^/   mcw-${job}_1.log: /"
check_reports "$job" 3 "done" || fail "reports of job $job"
mkdir -p "$tmp/decoded"
for n in "${names[@]}"; do
  "$mcw_real" decode --threads 1 -o "$tmp/decoded/$n.pc2" "$tmp/out/$n.mcw" >/dev/null ||
    fail "$n.mcw does not decode"
  [ "$(stat -c %s "$tmp/decoded/$n.pc2")" = "$(stat -c %s "$src/tests/data/fox.pc2")" ] ||
    fail "$n.mcw does not decode to as many points and frames as fox.pc2"
done
want=$(for n in "${names[@]}"; do echo "$n.mcw"; done; for t in 0 1 2; do echo "report-$job-$t.jsonl"; done)
have=$(ls -A "$tmp/out")
[ "$(sort <<<"$have")" = "$(sort <<<"$want")" ] ||
  fail "output folder holds $(tr '\n' ' ' <<<"$have"), want $(tr '\n' ' ' <<<"$want")"
say "5 archives, each in one report, all decode"
before=$(snapshot)

# --- 2: resubmission skips everything --------------------------------------
sleep 1 # so that a rewritten archive would show a new mtime
say "resubmitting the same array"
submit 0-2 "$list"
say "array job $job: sbatch exit $rc"
[ $rc -eq 0 ] || fail "second array job $job: sbatch --wait exit $rc, want 0"
check_reports "$job" 3 skipped || fail "reports of job $job"
[ "$(snapshot)" = "$before" ] || fail "archives changed on resubmission"
say "all 5 skipped, archives unchanged"

# --- 3: a bad input ends its task with 65, no requeue ----------------------
head -c 3000 "$src/tests/data/fox.pc2" >"$tmp/in/zbad.pc2"
cp "$src/tests/data/fox.obj" "$tmp/in/zbad.obj"
echo "$tmp/in/zbad.pc2" >"$tmp/bad.txt"
say "submitting a truncated input"
submit 0-0 "$tmp/bad.txt"
restarts=$(job_field "${job}_0" Restarts)
say "array job $job: sbatch exit $rc, $restarts"
[ $rc -eq 65 ] || fail "bad input: sbatch --wait exit $rc, want 65"
[ "$restarts" = Restarts=0 ] || fail "bad input: $restarts, want Restarts=0 (65 is not retried)"
grep -q '"status":"bad"' "$tmp/out/report-$job-0.jsonl" || fail "bad input not reported bad"
[ ! -e "$tmp/out/zbad.mcw" ] || fail "an archive was written for the bad input"

# --- 4: a task that keeps failing with 75 is requeued MCW_MAX_REQUEUE times -
head -n 1 "$list" >"$tmp/one.txt"
say "submitting a task whose mcw always exits 75 (MCW_MAX_REQUEUE=1)"
MCW_TEST_MODE=fail-always MCW_MAX_REQUEUE=1 submit 0-0 "$tmp/one.txt"
restarts=$(job_field "${job}_0" Restarts)
calls=$(wc -l <"$tmp/calls/${job}_0.log")
say "array job $job: sbatch exit $rc, $restarts, $calls runs"
[ $rc -eq 75 ] || fail "always 75: sbatch --wait exit $rc, want 75"
[ "$restarts" = Restarts=1 ] || fail "always 75: $restarts, want Restarts=1 (MCW_MAX_REQUEUE=1)"
[ "$calls" -eq 2 ] || fail "always 75: $calls runs, want 2"

# --- 5: scancel: mcw exits 75 on SIGTERM, the task is not requeued ----------
# cancel_check SCRIPT: submits SCRIPT with an mcw that waits, cancels it, and
# checks that it stays cancelled; sets job.
cancel_check() {
  local state restarts
  submitted=1
  job=$(MCW_TEST_MODE=hang timeout 20 sbatch --parsable --array=0-0 "$1" "$tmp/one.txt" "$tmp/out")
  job=${job%%;*}
  wait_for 30 "task ${job}_0 to start" test -e "$tmp/calls/${job}_0.running"
  scancel "${job}_0"
  gone() { [ -z "$(squeue -h -j "$job" -o %i)" ] && [ "$(job_field "${job}_0" JobState)" = JobState=CANCELLED ]; }
  poll 30 gone ||
    fail "job $job did not end after scancel: $(job_field "${job}_0" JobState) $(job_field "${job}_0" Restarts)"
  sleep 1 # a requeue would have been asked for by now
  state=$(job_field "${job}_0" JobState)
  restarts=$(job_field "${job}_0" Restarts)
  say "array job $job: $state $restarts"
  [ "$state" = JobState=CANCELLED ] || fail "scancel: $state, want CANCELLED"
  [ "$restarts" = Restarts=0 ] || fail "scancel: $restarts, want Restarts=0 (not requeued)"
}
say "submitting a task that waits, then scancel"
cancel_check "$script"
# Where mcw stops before the shell sees the signal, the shell asks for a
# requeue, which Slurm must refuse: a copy of the script whose trap does not
# note the signal stands for that case.
sed "s/^trap 'signalled=1' TERM INT$/trap ':' TERM INT/" "$script" >"$tmp/no-flag.sh"
! cmp -s "$script" "$tmp/no-flag.sh" || fail "no trap 'signalled=1' TERM INT line in $script"
say "the same with a shell that misses the signal"
cancel_check "$tmp/no-flag.sh"
grep -q "requeueing job ${job}_0 " "mcw-${job}_0.log" || fail "scancel: the shell did not try a requeue (mcw-${job}_0.log)"

say "PASS"
