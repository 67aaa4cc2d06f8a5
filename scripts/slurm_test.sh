#!/usr/bin/env bash
# The cluster path, tested for real: a one-node SLURM cluster on this machine runs
# experiments/slurm/sweep.sbatch as a 4-task array job and then its merge step; the merged result
# must be byte-identical to the same sweep run locally in one process.
#
#   bash scripts/slurm_test.sh [path/to/revreplay]      (default: build/revreplay, built if absent)
#
# Installs Debian's slurm-wlm and munge when they are missing (needs root and the package
# archive); where that is impossible it prints "SKIPPED: <why>" and exits 0. Everything the
# daemons need (munge key and socket, slurm.conf, state, spool, logs) lives in one temporary
# directory; the daemons are stopped and the directory removed on every exit.
# Environment: SLURM_TEST_TIMEOUT (seconds to wait for the jobs, default 600).
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
BIN=${1:-build/revreplay}
if [ ! -x "$BIN" ]; then bash scripts/setup.sh; fi
BIN=$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN")
CONFIG=experiments/main_small.ini
SWEEP_ARGS="--set trial.timeout=90"    # travels to both steps, as a cluster user's --set would
timeout_s=${SLURM_TEST_TIMEOUT:-600}

skip() { echo "SKIPPED: SLURM test: $*"; exit 0; }
need=()
for c in slurmctld slurmd sbatch munged mungekey; do
  command -v "$c" >/dev/null 2>&1 || PATH=$PATH:/usr/sbin command -v "$c" >/dev/null 2>&1 || need+=("$c")
done
export PATH=$PATH:/usr/sbin
if [ ${#need[@]} -gt 0 ]; then
  [ "$(id -u)" = 0 ] || skip "slurm-wlm/munge not installed (${need[*]} missing) and not root"
  command -v apt-get >/dev/null || skip "slurm-wlm/munge not installed and no apt-get"
  echo "== installing slurm-wlm and munge"
  if ! { DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends slurm-wlm munge \
           >/tmp/revreplay-slurm-apt.log 2>&1 ||
         { apt-get update >>/tmp/revreplay-slurm-apt.log 2>&1 &&
           DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends slurm-wlm munge \
             >>/tmp/revreplay-slurm-apt.log 2>&1; }; }; then
    tail -5 /tmp/revreplay-slurm-apt.log
    skip "apt-get could not install slurm-wlm and munge (log: /tmp/revreplay-slurm-apt.log)"
  fi
fi
[ "$(id -u)" = 0 ] || skip "the test starts slurmd, which must run as root (this is uid $(id -u))"

D=$(mktemp -d /tmp/revreplay-slurm.XXXXXX)
chmod 755 "$D"
mkdir -p "$D"/munge "$D"/state "$D"/spool "$D"/logs "$D"/out
chmod 700 "$D"/munge
export SLURM_CONF=$D/slurm.conf
pids=()
ok=0
cleanup() {
  set +e
  for p in "$D"/slurmd.pid "$D"/slurmctld.pid "$D"/munge/munged.pid; do
    [ -f "$p" ] && kill "$(cat "$p")" 2>/dev/null
  done
  sleep 1
  for p in "$D"/slurmd.pid "$D"/slurmctld.pid "$D"/munge/munged.pid; do
    [ -f "$p" ] && kill -9 "$(cat "$p")" 2>/dev/null
  done
  if [ "$ok" != 1 ]; then
    for f in "$D"/slurmctld.log "$D"/slurmd.log "$D"/logs/*; do
      [ -f "$f" ] && { echo "---- $f (last 15 lines)"; tail -15 "$f"; }
    done
  fi
  rm -rf "$D"
}
trap cleanup EXIT

# Two free TCP ports for slurmctld and slurmd (not the defaults, so a real cluster is untouched).
read -r p1 p2 < <(/usr/bin/python3 -c '
import socket
s=[socket.socket() for _ in range(2)]
[x.bind(("127.0.0.1",0)) for x in s]
print(*[x.getsockname()[1] for x in s])')
cpus=$(nproc)
host=$(hostname -s)

echo "== munge (socket $D/munge/munged.socket)"
mungekey --create --keyfile="$D/munge/munge.key" --force
chmod 400 "$D/munge/munge.key"
munged --force --socket="$D/munge/munged.socket" --key-file="$D/munge/munge.key" \
       --pid-file="$D/munge/munged.pid" --log-file="$D/munge/munged.log" \
       --seed-file="$D/munge/munged.seed"

cat >"$SLURM_CONF" <<EOF
ClusterName=revreplay-ci
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$p1
SlurmdPort=$p2
AuthType=auth/munge
AuthInfo=socket=$D/munge/munged.socket
CredType=cred/munge
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName=ci NodeHostname=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=1000 State=UNKNOWN
PartitionName=ci Nodes=ci Default=YES MaxTime=INFINITE State=UP
EOF
echo "== slurmctld and slurmd (ports $p1, $p2; $cpus CPUs)"
slurmctld -i
slurmd -N ci
for i in $(seq 60); do
  state=$(sinfo -h -n ci -o %T 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 1
done
[ "$state" = idle ] || { echo "FAIL: node never became idle (state '$state')"; exit 1; }

echo "== array job: 4 shards of $CONFIG, then the merge step"
common="ALL,CONFIG=$CONFIG,OUT=$D/out,REVREPLAY=$BIN,SWEEP_ARGS=$SWEEP_ARGS"
jid=$(sbatch --parsable --array=1-4 --cpus-per-task=1 --chdir="$repo" \
        --output="$D/logs/shard_%a.log" --export="$common" experiments/slurm/sweep.sbatch)
echo "   array job $jid submitted"
mid=$(sbatch --parsable --cpus-per-task=1 --dependency=afterok:"$jid" --chdir="$repo" \
        --output="$D/logs/merge.log" --export="$common,MERGE=1" experiments/slurm/sweep.sbatch)
echo "   merge job $mid submitted (after $jid)"
job_state() { scontrol -o show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | sort -u | tr '\n' ' '; }
t0=$SECONDS
while :; do
  st=$(job_state "$mid")
  case "$st" in *COMPLETED*|*FAILED*|*CANCELLED*|*TIMEOUT*|*NODE_FAIL*|*OUT_OF_MEMORY*) break ;; esac
  [ $((SECONDS - t0)) -lt "$timeout_s" ] || { echo "FAIL: jobs not done after ${timeout_s} s ($st)"; exit 1; }
  sleep 1
done
[ "$st" = "JobState=COMPLETED " ] || { echo "FAIL: merge job $mid: $st"; job_state "$jid"; exit 1; }
echo "   all jobs done in $((SECONDS - t0)) s"
for k in 1 2 3 4; do
  st=$(job_state "${jid}_$k")
  [ "$st" = "JobState=COMPLETED " ] || { echo "FAIL: array task $k: $st"; exit 1; }
  grep -q '"threads": 1' "$D/out/shard_$k/manifest_shard$k.json" &&
    grep -q '"threads_from": "SLURM_CPUS_PER_TASK' "$D/out/shard_$k/manifest_shard$k.json" ||
    { echo "FAIL: shard $k did not take its thread count from SLURM_CPUS_PER_TASK";
      grep -E '"threads' "$D/out/shard_$k/manifest_shard$k.json"; exit 1; }
done

echo "== the same sweep locally, in one process"
# shellcheck disable=SC2086
"$BIN" sweep --config "$CONFIG" $SWEEP_ARGS --out "$D/local" --quiet
n=0
while IFS= read -r f; do
  rel=${f#"$D/local/"}
  # the ownership marker names the command that wrote the directory (sweep here, merge there)
  case "$rel" in manifest.json|provenance.json|*/provenance.json|.revreplay-output.json) continue ;; esac
  cmp "$f" "$D/out/merged/$rel" || { echo "FAIL: $rel differs between SLURM and local runs"; exit 1; }
  n=$((n + 1))
done < <(find "$D/local" -type f | sort)
[ "$n" -ge 3 ] || { echo "FAIL: only $n result files compared"; exit 1; }
cmp <(cd "$D/local" && find . -type f ! -name manifest.json ! -name provenance.json | sort) \
    <(cd "$D/out/merged" && find . -type f ! -name manifest.json ! -name provenance.json | sort) ||
  { echo "FAIL: the merged directory holds other files than the local run"; exit 1; }
ok=1
echo "PASS: SLURM array (4 shards) + merge == local sweep, $n files byte-identical"
