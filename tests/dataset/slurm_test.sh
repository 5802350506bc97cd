#!/usr/bin/env bash
# A one-node Slurm cluster on localhost (munged + slurmctld + slurmd, generated slurm.conf in
# a temporary folder) runs scripts/slurm/generate.sbatch as a 4-task array and merge.sbatch;
# the dataset must be byte-identical to a single-process run. Every wait has a timeout; the
# daemons this script started are stopped on exit. Exit 77 (a visible "Skipped" in ctest)
# when it cannot run here, with the reason on stdout.
set -uo pipefail
simip=$(readlink -f "$1") work=$2
src=$(cd "$(dirname "$0")/../.." && pwd)
skip() { echo "SKIP: slurm test: $*"; exit 77; }
fail() { echo "FAIL: slurm test: $*"; for f in "$work"/*.log; do echo "--- $f"; tail -20 "$f"; done; exit 1; }

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  if [ "$(id -u)" -ne 0 ]; then skip "slurm-wlm/munge are not installed and we are not root to apt-get them"; fi
  echo "installing slurm-wlm and munge (apt-get)…"
  export DEBIAN_FRONTEND=noninteractive
  timeout 600 apt-get install -y --no-install-recommends slurm-wlm munge >/dev/null 2>&1 ||
    { timeout 300 apt-get update >/dev/null 2>&1 &&
      timeout 600 apt-get install -y --no-install-recommends slurm-wlm munge >/dev/null 2>&1; } ||
    skip "apt-get install slurm-wlm munge failed (no package mirror?)"
fi
[ "$(id -u)" -eq 0 ] || skip "slurmd needs root to start job steps as other users; run as root"

rm -rf "$work" && mkdir -p "$work"/{state,spool,munge}
chmod 700 "$work/munge"
host=$(hostname -s)
port=$((20000 + RANDOM % 20000))

pids=()
cleanup() {
  for f in "$work/slurmd.pid" "$work/slurmctld.pid" "$work/munge/munged.pid"; do
    [ -s "$f" ] && kill "$(cat "$f")" 2>/dev/null
  done
  sleep 1
  for f in "$work/slurmd.pid" "$work/slurmctld.pid" "$work/munge/munged.pid"; do
    [ -s "$f" ] && kill -9 "$(cat "$f")" 2>/dev/null
  done
  return 0
}
trap cleanup EXIT

# munge with its own key and socket.
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge/munge.key"
munged --force --key-file="$work/munge/munge.key" --socket="$work/munge/munge.sock" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munged.log" \
  --seed-file="$work/munge/munged.seed" 2>>"$work/munged.log" ||
  skip "munged does not start here: $(tail -1 "$work/munged.log")"

cat > "$work/slurm.conf" <<CONF
ClusterName=simiptest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/munge.sock
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
ReturnToService=2
MpiDefault=none
SwitchType=switch/none
SlurmdParameters=config_overrides
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf

slurmctld -i >>"$work/slurmctld.log" 2>&1 || skip "slurmctld does not start here: $(tail -1 "$work/slurmctld.log")"
slurmd >>"$work/slurmd.log" 2>&1 || skip "slurmd does not start here: $(tail -2 "$work/slurmd.log" | tr '\n' ' ')"

ready=0
for _ in $(seq 60); do
  state=$(timeout 5 sinfo -h -o %T 2>/dev/null | head -1)
  case "$state" in idle*|mixed*|allocated*) ready=1; break ;; esac
  sleep 1
done
[ $ready -eq 1 ] || skip "the node did not become idle in 60 s (state '$state'): $(grep -iE 'error|fatal' "$work/slurmd.log" "$work/slurmctld.log" | tail -2 | tr '\n' ' ')"

flags=(--scale 0.25 --captures-per-scene 2 --split train)
export OUT=$work/ds SCENES=4 SEED=4 SIMIP=$simip
jid=$(timeout 10 sbatch --parsable --array=0-3 --cpus-per-task=1 --output="$work/gen-%a.out" \
  "$src/scripts/slurm/generate.sbatch" "${flags[@]}") || fail "sbatch of the array failed"
mid=$(timeout 10 sbatch --parsable --dependency=afterok:"$jid" --output="$work/merge.out" \
  "$src/scripts/slurm/merge.sbatch") || fail "sbatch of the merge failed"
echo "array job $jid (4 tasks), merge job $mid"

done_=0
for _ in $(seq 300); do
  left=$(timeout 5 squeue -h -j "$jid,$mid" 2>/dev/null | wc -l)
  [ "$left" -eq 0 ] && { done_=1; break; }
  sleep 1
done
[ $done_ -eq 1 ] || fail "jobs still queued after 300 s: $(timeout 5 squeue 2>&1 | tail -5)"
state=$(timeout 5 scontrol show job "$mid" 2>/dev/null | grep -o 'JobState=[A-Z]*')
[ "$state" = "JobState=COMPLETED" ] || fail "merge job $state; $(cat "$work"/gen-*.out "$work/merge.out" 2>/dev/null | tail -5)"
tasks=$(ls "$work"/gen-*.out 2>/dev/null | wc -l)
[ "$tasks" -eq 4 ] || fail "$tasks array task logs, expected 4"

timeout 300 "$simip" generate --out "$work/single" --scenes 4 --seed 4 "${flags[@]}" --quiet ||
  fail "single-process run failed"
diff -r "$work/single" "$work/ds" >"$work/diff.txt" || fail "slurm dataset differs from the single run: $(head -5 "$work/diff.txt")"
echo "1 passed, 0 failed: 4-task Slurm array + merge = single process (byte-identical)"
