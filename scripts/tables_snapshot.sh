#!/usr/bin/env bash
# Runs every shipped study (configs/*.toml) at a reduced run count into DIR/<config stem>/, for
# behaviour-preserving refactors: snapshot before, snapshot after, then
#   python3 scripts/compare_tables.py BEFORE AFTER
# Usage: scripts/tables_snapshot.sh DIR [RUNS]   (RUNS default 24; gyromc must be built in release)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:?usage: scripts/tables_snapshot.sh DIR [RUNS]}
runs=${2:-24}
bin=${GYROMC:-target/release/gyromc}
mkdir -p "$dir"
for cfg in configs/*.toml; do
  stem=$(basename "$cfg" .toml)
  rm -rf "${dir:?}/$stem"
  # Exit codes 1 (failed runs beyond the allowance) and 3 (a check violated) still write tables.
  set +e
  "$bin" run "$cfg" --runs "$runs" --threads 2 --quiet --out "$dir/$stem" > "$dir/$stem.stdout" 2> "$dir/$stem.stderr"
  rc=$?
  set -e
  echo "$stem: exit $rc"
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 1 ] && [ "$rc" -ne 3 ]; then
    cat "$dir/$stem.stderr"; exit 1
  fi
done
