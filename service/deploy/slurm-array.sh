#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# mcw batch as a Slurm job array: every array task takes its share of the
# sorted input list (the shard comes from SLURM_ARRAY_TASK_ID and
# SLURM_ARRAY_TASK_COUNT). Resubmitting the same array is safe: inputs whose
# verified output exists are skipped, so only the missing ones are redone.
#
#   find /caches -name '*.pc2' > inputs.txt
#   sbatch --array=0-15 service/deploy/slurm-array.sh inputs.txt /archive/mcw
#
#SBATCH --job-name=mcw-batch
#SBATCH --cpus-per-task=8
#SBATCH --mem=8G
#SBATCH --time=04:00:00
#SBATCH --output=mcw-%A_%a.log
set -euo pipefail
list=${1:?usage: slurm-array.sh INPUT_LIST OUT_DIR}
out=${2:?usage: slurm-array.sh INPUT_LIST OUT_DIR}
mkdir -p "$out"
# Exit 75 (temporary failure) asks for a requeue; 65 means some input is bad
# (see the report); both leave every finished output in place.
exec mcw batch --files-from "$list" --out "$out" --kg 0.5 \
  --threads "${SLURM_CPUS_PER_TASK:-0}" \
  --report "$out/report-${SLURM_ARRAY_JOB_ID:-0}-${SLURM_ARRAY_TASK_ID:-0}.jsonl"
