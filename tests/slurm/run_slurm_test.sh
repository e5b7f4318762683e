#!/usr/bin/env bash
# docs/slurm.md's Slurm recipe on a real Slurm: starts munged, slurmctld and slurmd on this
# machine (one node with its CPUs and memory, everything on 127.0.0.1, every file in a
# temporary folder), submits bench/slurm_array.sh as job arrays and checks that every job
# of the batch ran exactly once, from the merged manifests and from `clshade batch --status`:
#
#   --array=0-3      a plain array: tasks 0..3 are shards 0/4..3/4
#   --array=1-4      an array starting at 1: the same shards
#   --array=0-6:2    a stepped array: tasks 0, 2, 4, 6 are shards 0/4..3/4
#   --array=0-7:3    a step that ends before B: tasks 0, 3, 6 (Slurm's MAX is 6), 0/3..2/3
#   --array=1,5,9    a list with no shard numbering: every task refuses, --status says so
#   --array=0-1      one task stopped midway, requeued (scontrol requeue: SIGTERM), resumed
#
#   tests/slurm/run_slurm_test.sh        CLSHADE=path/to/clshade (default build/host/clshade)
#
# Needs root and Debian's slurm-wlm and munge (build.sh installs them). Stops only the
# daemons it started, by their pids; CLSHADE_SLURM_KEEP=1 keeps the temporary folder.
# About a minute.
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
CLSHADE=${CLSHADE:-$ROOT/build/host/clshade}
START=$SECONDS

say() { echo "slurm test: $*"; }
fail() {
  echo "slurm test: FAILED: $*" >&2
  exit 1
}

[ -x "$CLSHADE" ] || fail "no clshade at $CLSHADE (build it first: bash build.sh build)"
for tool in munged slurmctld slurmd sbatch scontrol squeue jq; do
  command -v "$tool" >/dev/null || fail "$tool not found (apt-get install slurm-wlm munge jq)"
done
[ "$(id -u)" = 0 ] || fail "needs root (slurmd starts the tasks)"

T=$(mktemp -d /tmp/clshade-slurm-test.XXXXXX)
chmod 755 "$T" # munged wants every folder above its socket searchable
mkdir -m 755 "$T/run"
mkdir -m 700 "$T/munge" "$T/ctld" "$T/spool"
mkdir "$T/log" "$T/work"

# The daemons this script started, in start order; stopped in reverse, by pid only.
daemons=()
submitted=()
cleanup() {
  local rc=$?
  if [ ${#submitted[@]} -gt 0 ] && [ -n "${SLURM_CONF:-}" ]; then
    scancel "${submitted[@]}" 2>/dev/null || true
  fi
  for ((k = ${#daemons[@]} - 1; k >= 0; k--)); do
    kill "${daemons[k]}" 2>/dev/null || true
    for _ in $(seq 50); do
      kill -0 "${daemons[k]}" 2>/dev/null || break
      sleep 0.1
    done
  done
  if [ $rc -ne 0 ]; then
    echo "slurm test: daemon logs and task logs kept in $T (log/, work/)" >&2
    for f in "$T"/log/slurmctld.log "$T"/log/slurmd.log; do
      [ -f "$f" ] && { echo "== tail of $f" >&2; tail -n 15 "$f" >&2; }
    done
  elif [ "${CLSHADE_SLURM_KEEP:-0}" = 1 ]; then
    say "kept $T"
  else
    rm -rf "$T"
  fi
  exit $rc
}
trap cleanup EXIT
trap 'echo "slurm test: FAILED: line $LINENO: $BASH_COMMAND" >&2' ERR

# Two free ports on 127.0.0.1 next to each other (slurmctld, slurmd).
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
PORT=
for _ in $(seq 40); do
  p=$((20000 + RANDOM % 20000))
  if port_free "$p" && port_free $((p + 1)); then
    PORT=$p
    break
  fi
done
[ -n "$PORT" ] || fail "no two free ports found on 127.0.0.1"

# ---- munge: its own key, socket and files ------------------------------------------------
if command -v mungekey >/dev/null; then
  mungekey --create --keyfile="$T/munge/munge.key" >/dev/null
else
  dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 2>/dev/null
fi
chmod 600 "$T/munge/munge.key"
munged --foreground --force --socket="$T/run/munge.sock" --key-file="$T/munge/munge.key" \
  --pid-file="$T/run/munged.pid" --log-file="$T/log/munged.log" --seed-file="$T/munge/munged.seed" \
  >"$T/log/munged.out" 2>&1 &
daemons+=($!)
for _ in $(seq 50); do
  [ -S "$T/run/munge.sock" ] && break
  sleep 0.1
done
[ -S "$T/run/munge.sock" ] || fail "munged did not start: $(tail -n 3 "$T/log/munged.out")"

# ---- slurm.conf: one node, this machine's CPUs and memory, no cgroups, no accounting -----
NODE=$(hostname -s)
CPUS=$(nproc)
MEM_MB=$(($(awk '/^MemTotal:/ {print $2}' /proc/meminfo) / 1024 - 512))
export SLURM_CONF=$T/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=clshadetest
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# A requeued job waits cred_expire seconds before it starts again (default 120).
AuthInfo=socket=$T/run/munge.sock,cred_expire=10
StateSaveLocation=$T/ctld
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/run/slurmctld.pid
SlurmdPidFile=$T/run/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
SchedulerType=sched/builtin
ReturnToService=2
KillWait=5
MinJobAge=3600
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=test Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -f "$SLURM_CONF" >"$T/log/slurmctld.out" 2>&1 &
daemons+=($!)
slurmd -D -f "$SLURM_CONF" >"$T/log/slurmd.out" 2>&1 &
daemons+=($!)
for _ in $(seq 100); do
  [ "$(sinfo -h -n "$NODE" -o %t 2>/dev/null)" = idle ] && break
  sleep 0.2
done
[ "$(sinfo -h -n "$NODE" -o %t 2>/dev/null)" = idle ] || fail "node $NODE not idle: $(sinfo 2>&1 | tail -n 2)"
say "$(slurmctld -V) on $NODE: $CPUS CPUs, $MEM_MB MB, ports $PORT-$((PORT + 1)), state in $T"
say "started munged, slurmctld, slurmd (pids ${daemons[*]})"

# ---- the batches: small jobs on a tiny mesh ---------------------------------------------
# jobs.json: 10 jobs at 64x64 varying the light. slow.json: 48 jobs at 1024x1024, so that
# a task is usually still running when it is stopped and requeued.
write_jobs() { # FILE COUNT SIZE
  local file=$1 count=$2 size=$3 jobs="" i
  for ((i = 0; i < count; i++)); do
    jobs+="${jobs:+,}{\"output\": \"img$i.png\", \"set\": {\"lights.0.position\": [$((i % 5 - 2)), 1.5, 2, 1]}}"
  done
  cat >"$file" <<EOF
{"scene": {"image": {"width": $size, "height": $size},
           "camera": {"eye": [0.5, 0.5, 2], "target": [0.5, 0.5, 0], "up": [0, 1, 0], "fovy_deg": 45},
           "lights": [{"position": [1, 1, 2, 1], "ambient": [0.1, 0.1, 0.1, 0]}],
           "objects": [{"mesh": "$ROOT/tests/data/quad.obj"}]},
 "jobs": [$jobs]}
EOF
}
write_jobs "$T/work/jobs.json" 10 64
write_jobs "$T/work/slow.json" 48 1024
export CLSHADE # sbatch passes the environment to the tasks

# sbatch --array=SPEC with the README's command; prints the array's job id.
submit() { # NAME SPEC JOBFILE
  local id
  id=$(sbatch --parsable --array="$2" --cpus-per-task=1 --mem=1G --chdir="$T/work" \
    --output="$T/work/$1-%a.log" "$ROOT/bench/slurm_array.sh" "$3" "$T/work/out-$1")
  submitted+=("$id")
  echo "$id"
}
# Waits until no task of the array job $1 is pending or running.
wait_done() {
  for _ in $(seq 600); do
    [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0
    sleep 0.2
  done
  fail "job $1 still queued after 120 s: $(squeue -j "$1" 2>&1)"
}
# "TASK=STATE:EXIT ..." of every task of array job $1, in task order.
task_states() {
  scontrol -o show job "$1" | sed -n 's/.*ArrayTaskId=\([0-9]*\) .*JobState=\([A-Z_]*\) .* ExitCode=\([0-9:]*\) .*/\1=\2:\3/p' |
    sort -n | tr '\n' ' ' | sed 's/ $//'
}

# The requeue scenario first: it waits cred_expire after the requeue while the others run.
slow=$(submit requeue 0-1 "$T/work/slow.json")
plain=$(submit plain 0-3 "$T/work/jobs.json")
from1=$(submit from1 1-4 "$T/work/jobs.json")
stepped=$(submit stepped 0-6:2 "$T/work/jobs.json")
step3=$(submit step3 0-7:3 "$T/work/jobs.json")
listed=$(submit listed 1,5,9 "$T/work/jobs.json")
say "submitted --array=0-1 (job $slow, 48 jobs at 1024x1024), 0-3 ($plain), 1-4 ($from1), 0-6:2 ($stepped), 0-7:3 ($step3), 1,5,9 ($listed) (10 jobs at 64x64)"

# Task 0 of the requeue array: stop it (SIGSTOP) once it has finished a job, so that the
# requeue reaches it midway; Slurm then sends SIGCONT and SIGTERM, and clshade stops after
# the job it is on.
manifest0=$T/work/out-requeue/manifest-0-of-2.jsonl
pids=
for _ in $(seq 600); do
  # listpids wants the task's own job id (JobId=, not ARRAY_TASK).
  task_id=$(scontrol -o show job "${slow}_0" 2>/dev/null | sed -n 's/^JobId=\([0-9]*\) .*JobState=RUNNING.*/\1/p' || true)
  if [ -n "$task_id" ]; then
    listed_pids=$(scontrol listpids "$task_id" 2>&1 || true)
    pids=$(echo "$listed_pids" | awk 'NR > 1 && $3 == "batch" {print $1}')
    [ -n "$pids" ] && break
  fi
  sleep 0.1
done
[ -n "$pids" ] || fail "task ${slow}_0 did not start (scontrol listpids: ${listed_pids:-})"
for _ in $(seq 3000); do
  [ -s "$manifest0" ] && break
  sleep 0.02
done
kill -STOP $pids
rows_before=$(wc -l <"$manifest0")
scontrol requeue "${slow}_0"
say "requeue: stopped task ${slow}_0 (pid $pids) after $rows_before of its 24 jobs, scontrol requeue ${slow}_0"

status=0
check_array() { # NAME JOBID JOBFILE EXPECTED_TASK=SHARD...
  local name=$1 id=$2 jobs=$3
  shift 3
  wait_done "$id"
  local out=$T/work/out-$name states got expected_states="" t shard rows report rc=0
  states=$(task_states "$id")
  for t in "$@"; do expected_states+="${expected_states:+ }${t%=*}=COMPLETED:0:0"; done
  [ "$states" = "$expected_states" ] || {
    echo "slurm test: $name: tasks $states, expected $expected_states" >&2
    status=1
  }
  # Each task ran the shard derived by hand, and its manifest holds only that shard's jobs.
  got=""
  for t in "$@"; do
    shard=${t#*=}
    grep -q "in shard $shard (of " "$T/work/$name-${t%=*}.log" || {
      echo "slurm test: $name: task ${t%=*} did not run shard $shard: $(head -n 1 "$T/work/$name-${t%=*}.log")" >&2
      status=1
    }
    jq -e --argjson i "${shard%/*}" --argjson n "${shard#*/}" 'select(.job % $n != $i)' \
      "$out/manifest-${shard%/*}-of-${shard#*/}.jsonl" >/dev/null &&
      { echo "slurm test: $name: manifest-${shard%/*}-of-${shard#*/}.jsonl has another shard's job" >&2; status=1; }
    got+="${got:+ }${t%=*}->${shard}"
  done
  # [rows, distinct jobs, rows not done] of the merged manifests: [M, M, 0] for M jobs.
  rows=$(cat "$out"/manifest-*.jsonl | jq -c -s '[length, (map(.job) | unique | length), (map(select(.status != "done")) | length)]')
  local m
  m=$(jq '.jobs | length' "$jobs")
  [ "$rows" = "[$m,$m,0]" ] || { echo "slurm test: $name: merged manifests $rows, expected [$m,$m,0]" >&2; status=1; }
  report=$("$CLSHADE" batch "$jobs" -o "$out" --status) || rc=$?
  [ $rc = 0 ] || { echo "slurm test: $name: --status exit $rc: $report" >&2; status=1; }
  say "$name: tasks $got all COMPLETED; merged manifests $rows; $(echo "$report" | head -n 1)"
}

check_array plain "$plain" "$T/work/jobs.json" 0=0/4 1=1/4 2=2/4 3=3/4
check_array from1 "$from1" "$T/work/jobs.json" 1=0/4 2=1/4 3=2/4 4=3/4
check_array stepped "$stepped" "$T/work/jobs.json" 0=0/4 2=1/4 4=2/4 6=3/4
check_array step3 "$step3" "$T/work/jobs.json" 0=0/3 3=1/3 6=2/3

# The list: every task refuses with the variables named; --status finds every job missing.
wait_done "$listed"
states=$(task_states "$listed")
[ "$states" = "1=FAILED:2:0 5=FAILED:2:0 9=FAILED:2:0" ] || {
  echo "slurm test: listed: tasks $states, expected each FAILED:2:0" >&2
  status=1
}
for t in 1 5 9; do
  grep -q "the array's task ids are not evenly spaced" "$T/work/listed-$t.log" || {
    echo "slurm test: listed: task $t: $(cat "$T/work/listed-$t.log")" >&2
    status=1
  }
done
rc=0
report=$("$CLSHADE" batch "$T/work/jobs.json" -o "$T/work/out-listed" --status 2>&1) || rc=$?
[ $rc = 4 ] && echo "$report" | grep -q "10 missing" || {
  echo "slurm test: listed: --status exit $rc: $report" >&2
  status=1
}
say "1,5,9: tasks $states; $(sed 's/^clshade: error: //' "$T/work/listed-5.log" | head -n 1)"
say "1,5,9: --status exit $rc: $(echo "$report" | head -n 1)"

# The requeued task: its log holds both runs; the second resumed after the first's jobs.
check_array requeue "$slow" "$T/work/slow.json" 0=0/2 1=1/2
log=$T/work/requeue-0.log
first=$(grep -m 1 "jobs in shard 0/2" "$log" || true)
second=$(grep "jobs in shard 0/2" "$log" | sed -n 2p)
restarts=$(scontrol -o show job "${slow}_0" | sed -n 's/.*Restarts=\([0-9]*\).*/\1/p')
done_first=$(echo "$second" | sed -n 's/.*, \([0-9]*\) already done, \([0-9]*\) to run.*/\1/p')
left=$(echo "$second" | sed -n 's/.*, \([0-9]*\) already done, \([0-9]*\) to run.*/\2/p')
# The verdict must not depend on the machine's speed: how many jobs the first run finishes
# before Slurm's SIGTERM reaches it varies, so the check is that the second run resumed from
# the first's rows (none redone: the merged manifests above hold each job once).
if [ "$restarts" != 1 ] || [ -z "$done_first" ] || [ "$done_first" -lt "$rows_before" ]; then
  echo "slurm test: requeue: restarts $restarts; first run: $first; second run: ${second:-none}" >&2
  status=1
fi
stopped=$(grep -m 1 'stopped early' "$log" | sed 's/; [0-9]* G-buffers.*//' || true)
[ -n "$stopped" ] || stopped="clshade batch: finished its jobs before the SIGTERM"
say "requeue: first run: ${first#*: } -> SIGTERM -> ${stopped#*: }" | sed 's/ on [^;>]* ->/ ->/'
say "requeue: second run (Restarts=$restarts): ${second#*: }" | sed 's/ on [^;>]*$//'


[ $status = 0 ] || fail "see above"
say "passed: 6 arrays, 20 tasks, every job ran exactly once ($((SECONDS - START)) s)"
