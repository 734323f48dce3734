#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# mcw batch as a Slurm job array: every array task takes its share of the
# sorted input list (the shard comes from SLURM_ARRAY_TASK_ID and
# SLURM_ARRAY_TASK_COUNT), encodes it with as many threads as the task has
# CPUs (SLURM_CPUS_PER_TASK) and appends one JSON line per input to
# OUT_DIR/report-JOBID-TASK.jsonl. Resubmitting the same array is safe:
# inputs whose verified output exists are skipped, so only the missing ones
# are redone.
#
#   find /caches -name '*.pc2' > inputs.txt
#   sbatch --array=0-15 service/deploy/slurm-array.sh inputs.txt /archive/mcw
#
# Exit status of a task: 0 when its inputs are all done; 65 when some input
# is bad (listed in the report): not retried, a rerun would fail the same
# way, the task's other inputs are still done. 75 (a temporary failure: disk
# full, I/O error) requeues the task with `scontrol requeue` (hence
# --requeue below), at most MCW_MAX_REQUEUE times (default 3, counted by
# SLURM_RESTART_COUNT); when it runs again it redoes only what it had not
# finished (its log, opened for append, keeps every run). A task stopped by a
# signal (scancel, time limit) is not requeued.
# tests/deploy/slurm_test.sh runs this script on a one-node Slurm cluster.
#
#SBATCH --job-name=mcw-batch
#SBATCH --cpus-per-task=8
#SBATCH --mem=8G
#SBATCH --time=04:00:00
#SBATCH --output=mcw-%A_%a.log
#SBATCH --open-mode=append
#SBATCH --requeue
set -uo pipefail
list=${1:?usage: slurm-array.sh INPUT_LIST OUT_DIR}
out=${2:?usage: slurm-array.sh INPUT_LIST OUT_DIR}

# On scancel or at the time limit Slurm sends SIGTERM to every process of the
# task and mcw stops with 75, which must not bring the task back. The trap
# keeps this shell alive until mcw has stopped cleanly (once the script exits,
# Slurm kills what is left of the task) and notes the signal; where mcw
# stopped before this shell got it, "requeue Incomplete" below refuses, the
# job being CANCELLED or TIMEOUT by then.
signalled=0
trap 'signalled=1' TERM INT

rc=0
if mkdir -p "$out"; then
  mcw batch --files-from "$list" --out "$out" --kg 0.5 \
    --threads "${SLURM_CPUS_PER_TASK:-0}" \
    --report "$out/report-${SLURM_ARRAY_JOB_ID:-0}-${SLURM_ARRAY_TASK_ID:-0}.jsonl" || rc=$?
else
  rc=75
fi

restarts=${SLURM_RESTART_COUNT:-0}
if [ "$rc" -eq 75 ] && [ "$signalled" -eq 0 ] && [ -n "${SLURM_JOB_ID:-}" ] &&
  [ "$restarts" -lt "${MCW_MAX_REQUEUE:-3}" ]; then
  # This task only: one array task's SLURM_JOB_ID is also the array's id,
  # and requeueing that id would requeue every task of the array.
  task=$SLURM_JOB_ID
  [ -z "${SLURM_ARRAY_JOB_ID:-}" ] || task=${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}
  echo "mcw batch: temporary failure (exit 75), requeueing job $task" \
    "(restart $((restarts + 1)) of at most ${MCW_MAX_REQUEUE:-3})" >&2
  # The requeue ends this run; the task starts again from the top.
  scontrol requeue Incomplete "$task" || echo "not requeued: scontrol requeue $task failed" >&2
fi
exit "$rc"
