#!/usr/bin/env bash
# Tests the Slurm scripts on a real Slurm: installs Slurm and MUNGE from Debian's packages when
# missing (slurm-wlm: slurmctld + slurmd; munge), starts a one-node cluster on this machine
# (its own slurm.conf and state under a temporary directory), submits the job array of a small
# study (scripts/slurm/submit.sh: N shards + a merge job with --dependency=afterok), waits,
# compares the merged tables with a single-process run of the same study value for value
# (scripts/compare_tables.py), and stops the daemons it started. Needs root (apt-get, daemons)
# and pyarrow. Exit 0 when the tables are identical.
#
# Usage: scripts/slurm/test_one_node.sh [N shards, default 4] [runs, default 96]
# Environment: GYROMC (binary, default target/release/gyromc; built if missing),
#              GYROMC_SLURM_CONFIG (study, default configs/smoke.toml),
#              GYROMC_SLURM_WAIT_S (longest wait for the merge job, default 600 s),
#              GYROMC_SLURM_SINGLE (the results directory of a single-process run of the same
#              study and runs, compared instead of running one here: a large study's).
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$(pwd)
n=${1:-4}
runs=${2:-96}
config=${GYROMC_SLURM_CONFIG:-configs/smoke.toml}
start=$(date +%s)

if [ ! -x "${GYROMC:-target/release/gyromc}" ]; then
  cargo build --release --locked
fi
gyromc=$(realpath "${GYROMC:-target/release/gyromc}")

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  echo "== installing slurm-wlm and munge (Debian packages)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq slurm-wlm munge >/dev/null
fi
echo "== $(slurmctld -V)"
python3 -c 'import pyarrow' 2>/dev/null || python3 -m pip install --quiet pyarrow

work=$(mktemp -d /tmp/gyromc-slurm.XXXXXX)
chmod 755 "$work"
mkdir -p "$work/state" "$work/spool" "$work/log" "$work/run"
host=$(hostname -s)
cpus=$(nproc)
mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
conf="$work/slurm.conf"
cat >"$conf" <<CONF
ClusterName=gyromctest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
SlurmctldPort=${GYROMC_SLURMCTLD_PORT:-16817}
SlurmdPort=${GYROMC_SLURMD_PORT:-16818}
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/run/slurmctld.pid
SlurmdPidFile=$work/run/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
MpiDefault=none
ReturnToService=2
SlurmdTimeout=60
InactiveLimit=0
MinJobAge=300
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
CONF
export SLURM_CONF="$conf"

started_munge=""
cleanup() {
  set +e
  echo "== stopping the daemons this script started"
  for d in slurmd slurmctld; do
    if [ -s "$work/run/$d.pid" ]; then
      pid=$(cat "$work/run/$d.pid")
      kill "$pid" 2>/dev/null
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -0 "$pid" 2>/dev/null && kill -9 "$pid"
    fi
  done
  if [ -n "$started_munge" ] && [ -s /run/munge/munged.pid ]; then
    pid=$(cat /run/munge/munged.pid)
    kill "$pid" 2>/dev/null
    for _ in $(seq 50); do [ -S /run/munge/munge.socket.2 ] || break; sleep 0.1; done
  fi
  echo "Slurm test files kept in $work"
}
trap cleanup EXIT

echo "== munge"
# A running munged answers; a zombie (or none) does not.
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  [ -s /etc/munge/munge.key ] || mungekey --create --force
  chown munge:munge /etc/munge/munge.key 2>/dev/null || true
  chmod 400 /etc/munge/munge.key
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
  if id munge >/dev/null 2>&1; then
    runuser -u munge -- /usr/sbin/munged
  else
    /usr/sbin/munged --force
  fi
  started_munge=1
fi
munge -n | unmunge >/dev/null

echo "== slurmctld and slurmd (one node: $host, $cpus CPUs), config $conf"
slurmctld -f "$conf"
slurmd -f "$conf"
for _ in $(seq 120); do
  state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
  case "$state" in idle*|mixed*|allocated*) break ;; esac
  sleep 0.5
done
sinfo
case "$(sinfo -h -n "$host" -o %T)" in idle*|mixed*|allocated*) ;; *)
  echo "node did not become idle"; tail -20 "$work/log/slurmctld.log" "$work/log/slurmd.log"; exit 1 ;;
esac

out="$work/sharded/study"
single="$work/single/study"
mkdir -p "$(dirname "$out")" "$(dirname "$single")"
echo "== submitting $n shards of $config ($runs runs) and the merge job"
cd "$work/log"   # job output files land here
ids=$(SBATCH_ARGS="--cpus-per-task=1" GYROMC="$gyromc" \
  "$repo/scripts/slurm/submit.sh" "$repo/$config" "$out" "$n" --runs "$runs")
echo "$ids"
merge=$(echo "$ids" | sed -n 's/.*merge job \([0-9]*\).*/\1/p')
for _ in $(seq "${GYROMC_SLURM_WAIT_S:-600}"); do
  squeue -h -j "$merge" 2>/dev/null | grep -q . || break
  sleep 1
done
cd "$repo"
squeue
cat "$work"/log/gyromc-shard-*.out "$work"/log/gyromc-merge-*.out
test -s "$out/manifest.json" || { echo "FAIL: the merge job wrote no manifest"; exit 1; }
test -s "$work/log/gyromc-merge-$merge.out" || { echo "FAIL: merge job $merge left no output"; exit 1; }

echo "== single-process run and comparison"
if [ -n "${GYROMC_SLURM_SINGLE:-}" ]; then
  ln -s "$(realpath "$GYROMC_SLURM_SINGLE")" "$single"
else
  "$gyromc" run "$config" --runs "$runs" --out "$single" --quiet
fi
rm -rf "$out/shards"
python3 scripts/compare_tables.py "$work/single" "$work/sharded"
echo "== Slurm one-node test ok: $n shards + merge equal one process ($(( $(date +%s) - start )) s)"
