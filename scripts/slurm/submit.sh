#!/usr/bin/env bash
# Submits a gyromc study as a Slurm job array of N shards plus a merge job that runs when every
# shard has succeeded (--dependency=afterok). Prints the two job ids.
#
# Usage: scripts/slurm/submit.sh CONFIG OUT N [gyromc run arguments, e.g. --runs 100000]
# Environment: GYROMC (binary; default: gyromc on PATH), SBATCH_ARGS (extra sbatch arguments
# for both jobs, e.g. "--partition=compute --time=02:00:00").
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 CONFIG OUT N [gyromc run arguments]" >&2
  exit 2
fi
config=$1 out=$2 n=$3
shift 3
here="$(cd "$(dirname "$0")" && pwd)"
export GYROMC_CONFIG="$config" GYROMC_OUT="$out" GYROMC_SHARDS="$n" GYROMC_ARGS="$*"
export GYROMC="${GYROMC:-gyromc}"
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array="0-$((n - 1))" --export=ALL \
  "$here/gyromc_array.sbatch")
array=${array%%;*}
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency="afterok:$array" --export=ALL \
  "$here/gyromc_merge.sbatch")
merge=${merge%%;*}
echo "array job $array ($n shards), merge job $merge"
