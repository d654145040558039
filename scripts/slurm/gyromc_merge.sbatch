#!/usr/bin/env bash
# Merges the shards of a gyromc study into its tables once the array is done. Submit it with a
# dependency on the array job (`--dependency=afterok:<array job id>` waits for every task and
# runs only if all of them succeeded):
#   sbatch --dependency=afterok:12345 --export=ALL,GYROMC_OUT=results/smoke \
#          scripts/slurm/gyromc_merge.sbatch
# Environment: GYROMC_OUT (results directory), GYROMC (binary, default: gyromc on PATH).
#SBATCH --job-name=gyromc-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=gyromc-merge-%j.out
set -euo pipefail
: "${GYROMC_OUT:?set GYROMC_OUT to the results directory}"
exec "${GYROMC:-gyromc}" merge "$GYROMC_OUT"
