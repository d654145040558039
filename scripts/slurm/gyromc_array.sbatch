#!/usr/bin/env bash
# One shard of a gyromc study per Slurm array task: task I of N runs `gyromc run --shard I/N`,
# writing its chunk files under $GYROMC_OUT/shards/shard-I-of-N/. With --resume, a requeued or
# re-submitted task continues from its finished chunks instead of starting again.
#
# Submit (N shards, here 8; scripts/slurm/submit.sh does this and the merge job for you):
#   sbatch --array=0-7 --export=ALL,GYROMC_CONFIG=configs/smoke.toml,GYROMC_OUT=results/smoke \
#          scripts/slurm/gyromc_array.sbatch
#
# Environment: GYROMC_CONFIG (study file), GYROMC_OUT (results directory on a shared
# filesystem), GYROMC (binary, default: gyromc on PATH), GYROMC_SHARDS (N, default: the
# array's task count), GYROMC_ARGS (more `gyromc run` arguments, e.g. "--runs 100000").
#SBATCH --job-name=gyromc-shard
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --output=gyromc-shard-%A_%a.out
set -euo pipefail
: "${GYROMC_CONFIG:?set GYROMC_CONFIG to the study file}"
: "${GYROMC_OUT:?set GYROMC_OUT to the results directory}"
: "${SLURM_ARRAY_TASK_ID:?run this as a job array (sbatch --array=0-(N-1))}"
n="${GYROMC_SHARDS:-${SLURM_ARRAY_TASK_COUNT:?set GYROMC_SHARDS to N}}"
# Word splitting of GYROMC_ARGS is intended (several arguments).
# shellcheck disable=SC2086
exec "${GYROMC:-gyromc}" run "$GYROMC_CONFIG" --out "$GYROMC_OUT" \
  --shard "$SLURM_ARRAY_TASK_ID/$n" --threads "${SLURM_CPUS_PER_TASK:-0}" --quiet --resume \
  ${GYROMC_ARGS:-}
