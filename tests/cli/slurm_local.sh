#!/usr/bin/env bash
# scripts/sweep.sh --slurm against a real scheduler: a private single-node Slurm on localhost
# (munged on its own socket, slurmctld + slurmd from a generated slurm.conf, every state, spool,
# log and pid file in a temp dir, free ports), torn down afterwards. Then
#  1. a 2 agents x 2 seeds sweep (its dataset collected into a --set path) runs as one array
#     job under --root, every task COMPLETED, and scripts/aggregate lists both agents with 2 seeds;
#  2. resume: one task of a longer sweep is scancel'ed after its first checkpoint (its otql
#     process must be gone), the other finishes; resubmitting the same sweep resumes the killed
#     run ("resumed from" in its run.log, it reaches its last step) and skips the finished one.
# Exit 77 (skipped) where the Slurm or munge packages are not installed.
#   bash tests/cli/slurm_local.sh OTQL_BINARY SOURCE_DIR
set -uo pipefail
otql_in=$1
src=$(cd "$2" && pwd)
for c in slurmctld slurmd sbatch squeue scancel scontrol sinfo munged mungekey munge unmunge; do
  command -v "$c" >/dev/null 2>&1 || { echo "slurm_local: skipped ($c not installed: apt-get install slurmctld slurmd slurm-client munge)"; exit 77; }
done
start=$SECONDS
# Slurm/sbatch settings of a surrounding job or of the caller would leak into ours.
for v in $(compgen -e | grep -E '^(SLURM|SBATCH|SALLOC|SRUN)_' || true); do unset "$v"; done

tmp=$(mktemp -d /tmp/slurm_local.XXXXXX)
chmod 755 "$tmp"  # munged wants its socket's directories searchable by all
pids=()
fail() { echo "FAIL: $*"; exit 1; }
show_logs() { for f in "$tmp"/*.log; do echo "--- $f"; tail -20 "$f"; done; }
# Every process with its cwd or an open file under $tmp: the daemons, slurmstepd (its spool
# sockets, the slurmd log), batch scripts and otql runs (their output files).
procs_in() {
  find /proc/[0-9]*/cwd /proc/[0-9]*/fd -maxdepth 1 \( -lname "$1" -o -lname "$1/*" \) 2>/dev/null |
    cut -d/ -f3 | sort -u | grep -vx -e "$$" -e "$BASHPID" || true
}
cleanup() {
  local rc=$? p left
  trap - EXIT INT TERM HUP
  if [ -S "$tmp/munge.sock" ] && [ -n "${SLURM_CONF:-}" ]; then
    scancel --quiet --user="$(id -un)" 2>/dev/null
    for _ in $(seq 1 50); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.2; done
  fi
  for p in "${pids[@]+"${pids[@]}"}"; do kill "$p" 2>/dev/null; done
  for _ in $(seq 1 50); do
    left=0; for p in "${pids[@]+"${pids[@]}"}"; do kill -0 "$p" 2>/dev/null && left=1; done
    [ "$left" = 0 ] && break; sleep 0.1
  done
  for p in "${pids[@]+"${pids[@]}"}"; do kill -9 "$p" 2>/dev/null; done
  left=$(procs_in "$tmp")
  if [ -n "$left" ]; then
    echo "slurm_local: killing leftover processes: $(ps -o pid=,args= -p "$(tr '\n' , <<<"$left" | sed 's/,$//')" 2>/dev/null | tr '\n' ';')"
    kill -9 $left 2>/dev/null
    sleep 0.5
  fi
  wait 2>/dev/null
  rm -rf "$tmp"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 1' INT TERM HUP

# The binary may be relinked by a build while the runs go on: the runs use a private copy.
cp "$otql_in" "$tmp/otql" || fail "cannot copy $otql_in"
export OTQL=$tmp/otql

# --- the scheduler ---------------------------------------------------------------------------
mkdir -p "$tmp/state" "$tmp/spool"
mungekey --create --keyfile="$tmp/munge.key" >/dev/null 2>&1 || fail "mungekey"
munged -F --socket="$tmp/munge.sock" --key-file="$tmp/munge.key" --pid-file="$tmp/munged.pid" \
  --log-file="$tmp/munged.log" --seed-file="$tmp/munged.seed" >"$tmp/munged.out.log" 2>&1 </dev/null &
pids+=($!)
for _ in $(seq 1 100); do munge -S "$tmp/munge.sock" -n 2>/dev/null | unmunge -S "$tmp/munge.sock" >/dev/null 2>&1 && break; sleep 0.1; done
munge -S "$tmp/munge.sock" -n | unmunge -S "$tmp/munge.sock" >/dev/null 2>&1 || { show_logs; fail "munged did not start"; }

read -r port_ctld port_d < <(/usr/bin/python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
node=$(hostname -s)
user=$(id -un)
cat >"$tmp/slurm.conf" <<EOF
ClusterName=otqltest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$port_ctld
SlurmdPort=$port_d
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge.sock
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/builtin
MailProg=/bin/true
ReturnToService=2
KillWait=2
InactiveLimit=0
MinJobAge=600
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$tmp/slurm.conf
slurmctld -D -i -f "$SLURM_CONF" >"$tmp/slurmctld.out.log" 2>&1 </dev/null &
pids+=($!)
slurmd -D -N "$node" -f "$SLURM_CONF" >"$tmp/slurmd.out.log" 2>&1 </dev/null &
pids+=($!)
for _ in $(seq 1 150); do [ "$(sinfo -h -n "$node" -o %T 2>/dev/null)" = idle ] && break; sleep 0.2; done
[ "$(sinfo -h -n "$node" -o %T 2>/dev/null)" = idle ] || { sinfo; show_logs; fail "the node did not come up idle"; }
echo "slurm: $(sinfo -V) up on $node ($(nproc) CPUs) in $((SECONDS - start)) s"

# --- helpers ----------------------------------------------------------------------------------
cd "$src"
# submit OUT sweep.sh-args...: run sweep.sh --slurm, set $jid from "Submitted batch job N".
submit() {
  local out=$1; shift
  local rc=0
  scripts/sweep.sh --slurm --root "$tmp/r" "$@" >"$tmp/$out" 2>&1 || rc=$?
  [ "$rc" = 0 ] || { cat "$tmp/$out"; fail "sweep.sh --slurm exit $rc"; }
  jid=$(sed -n 's/^Submitted batch job \([0-9][0-9]*\)$/\1/p' "$tmp/$out")
  [ -n "$jid" ] || { cat "$tmp/$out"; fail "sweep.sh --slurm submitted nothing"; }
}
# wait_gone JOB SECONDS: until squeue no longer lists JOB (an array or one task of it).
wait_gone() {
  local t0=$SECONDS
  while [ -n "$(squeue -h -j "$1" 2>/dev/null)" ]; do
    [ $((SECONDS - t0)) -lt "$2" ] || { squeue; show_logs; fail "job $1 still queued after $2 s"; }
    sleep 0.5
  done
}
# states JOB: "task=STATE" per array task, sorted.
states() {
  scontrol -o show job "$1" | tr ' ' '\n' | awk -F= '$1 == "ArrayTaskId" {t = $2} $1 == "JobState" {print t "=" $2}' | sort
}
has() { grep -qF -- "$2" "$1" || { echo "--- $1"; cat "$1"; fail "$1 lacks '$2'"; }; }

# --- 1. a 2 x 2 sweep as one array job ----------------------------------------------------------
tiny="runner.steps=2 runner.eval_every=2 runner.eval_episodes=1 runner.checkpoint_every=2 runner.log_every=1 runner.batch=8"
t0=$SECONDS
submit grid.out --name grid --agents "flow_bc otql" --tasks pointmaze-medium-task1 --seeds "0 1" --jobs 2 --threads 1 \
  --set "dataset.path=$tmp/data/m.h5 $tiny" --collect-set "episodes=2 episode_steps=20"
has "$tmp/grid.out" "dataset $tmp/data/m.h5: missing, collecting:"
[ -f "$tmp/data/m.h5" ] || fail "the dataset was not collected into the --set path"
[ "$(wc -l <"$tmp/r/grid/jobs.txt")" = 4 ] || fail "4 lines expected in jobs.txt"
has "$tmp/r/grid/sweep.sbatch" "#SBATCH --array=0-3%2"
wait_gone "$jid" 90
got=$(states "$jid" | tr '\n' ' ')
[ "$got" = "0=COMPLETED 1=COMPLETED 2=COMPLETED 3=COMPLETED " ] || { show_logs; fail "array $jid: $got"; }
for agent in flow_bc otql; do
  for s in 0 1; do
    run=$tmp/r/grid/pointmaze-medium-task1/$agent/seed$s
    [ -f "$run/summary.json" ] || { cat "$run/run.log" 2>/dev/null; fail "$agent seed $s did not finish"; }
  done
done
[ "$(cat "$tmp"/r/grid/slurm-"$jid"_*.out | grep -c '^done  ')" = 4 ] || { cat "$tmp"/r/grid/slurm-*.out; fail "4 'done' lines expected"; }
/usr/bin/python3 scripts/aggregate "$tmp/r/grid" >"$tmp/agg.md" 2>"$tmp/agg.err" || { cat "$tmp/agg.err"; fail "aggregate"; }
cat "$tmp/agg.md"
for agent in flow_bc otql; do
  grep -q "^| pointmaze-medium-task1 | $agent | 2 | " "$tmp/agg.md" || fail "aggregate lacks $agent with 2 seeds"
done
[ "$(grep -c '^| pointmaze-medium-task1 |' "$tmp/agg.md")" = 2 ] || fail "aggregate: 2 rows expected"
echo "grid: array $jid, 4 tasks COMPLETED in $((SECONDS - t0)) s"

# --- 2. scancel one task mid-run, resubmit: resumed, finished one skipped -------------------
t0=$SECONDS
long="runner.steps=1500 runner.eval_every=1500 runner.eval_episodes=1 runner.checkpoint_every=50 runner.log_every=100 runner.batch=8"
args=(--name resume --agents flow_bc --tasks pointmaze-medium-task1 --seeds "0 1" --jobs 2 --threads 1
      --set "dataset.path=$tmp/data/m.h5 $long")
submit resume1.out "${args[@]}"
jid1=$jid
out0=$tmp/r/resume/pointmaze-medium-task1/flow_bc/seed0   # array task 0 (line 1 of jobs.txt)
out1=$tmp/r/resume/pointmaze-medium-task1/flow_bc/seed1
head -1 "$tmp/r/resume/jobs.txt" | grep -qF "$out0 " || fail "line 1 of jobs.txt is not $out0"
for _ in $(seq 1 600); do [ -f "$out0/checkpoints/last" ] && break; sleep 0.1; done
[ -f "$out0/checkpoints/last" ] || { show_logs; fail "no checkpoint of $out0 within 60 s"; }
scancel "${jid1}_0" || fail "scancel ${jid1}_0"
[ ! -f "$out0/summary.json" ] || fail "the run finished before it could be killed"
echo "cancelled ${jid1}_0 at $(cat "$out0/checkpoints/last")"
wait_gone "${jid1}_0" 30
for _ in $(seq 1 50); do [ -z "$(procs_in "$out0")" ] && break; sleep 0.2; done
[ -z "$(procs_in "$out0")" ] || fail "processes of the cancelled task are still running: $(procs_in "$out0" | tr '\n' ' ')"
wait_gone "$jid1" 120
got=$(states "$jid1" | tr '\n' ' ')
[ "$got" = "0=CANCELLED 1=COMPLETED " ] || { show_logs; fail "array $jid1: $got"; }
[ ! -f "$out0/summary.json" ] || fail "the cancelled run has a summary.json"
[ -f "$out1/summary.json" ] || { cat "$out1/run.log"; fail "seed 1 did not finish"; }
sum1=$(cksum <"$out1/summary.json")
lock=$([ -d "$out0/.lock" ] && echo "left a stale lock" || echo "no lock left")
submit resume2.out "${args[@]}"
jid2=$jid
wait_gone "$jid2" 120
got=$(states "$jid2" | tr '\n' ' ')
[ "$got" = "0=COMPLETED 1=COMPLETED " ] || { show_logs; fail "array $jid2: $got"; }
has "$tmp/r/resume/slurm-${jid2}_1.out" "skip  $out1 (finished)"
has "$tmp/r/resume/slurm-${jid2}_0.out" "done  $out0"
has "$out0/run.log" "resumed from"
[ -f "$out0/summary.json" ] || fail "the killed run did not finish on resubmission"
grep -q '"steps": 1500,' "$out0/summary.json" || fail "the resumed run did not reach step 1500"
[ "$sum1" = "$(cksum <"$out1/summary.json")" ] || fail "the finished run was run again"
! grep -q "resumed from" "$out1/run.log" || fail "the finished run was resumed"
echo "resume: cancelled task ($lock) $(grep -o 'resumed from .* at step [0-9]*' "$out0/run.log" | sed "s|$tmp/||"), finished one skipped, in $((SECONDS - t0)) s"
# --- 3. preemption: a --requeue sweep's task requeued mid-run ---------------------------------
# `scontrol requeue` does what a preemption in REQUEUE mode does: SIGTERM to the task's processes
# (otql checkpoints the step it is at and exits 143), then the task back in the queue, where it
# runs again and resumes the run. Its logs must equal an uninterrupted run's.
t0=$SECONDS
long3="runner.steps=1500 runner.eval_every=500 runner.eval_episodes=1 runner.checkpoint_every=500 runner.log_every=100 runner.batch=8"
submit preempt.out --name preempt --agents flow_bc --tasks pointmaze-medium-task1 --seeds 0 --jobs 1 --threads 1 --requeue \
  --set "dataset.path=$tmp/data/m.h5 $long3"
has "$tmp/r/preempt/sweep.sbatch" "#SBATCH --requeue"
out3=$tmp/r/preempt/pointmaze-medium-task1/flow_bc/seed0
for _ in $(seq 1 600); do grep -q "\] step [0-9]*00: " "$out3/log.txt" 2>/dev/null && break; sleep 0.1; done
[ ! -f "$out3/summary.json" ] || fail "the run finished before it could be preempted"
scontrol requeue "${jid}_0" || scontrol requeue "$jid" || fail "scontrol requeue $jid"
wait_gone "$jid" 180
got=$(states "$jid" | tr '\n' ' ')
[ "$got" = "0=COMPLETED " ] || { show_logs; cat "$tmp/r/preempt/"slurm-*.out; fail "array $jid after the requeue: $got"; }
has "$out3/log.txt" "SIGTERM at step"
has "$out3/log.txt" "resumed from"
grep -q '"steps": 1500,' "$out3/summary.json" || fail "the requeued run did not reach step 1500"
"$tmp/otql" train --config configs/pointmaze/medium_flow_bc.yaml task=pointmaze-medium-task1 seed=0 \
  dataset.path="$tmp/data/m.h5" $long3 threads=1 --out "$tmp/r/straight" >/dev/null 2>&1 || fail "the uninterrupted run"
untimed() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) skip[i] = ($i ~ /wall_time_s|steps_per_s|ms_per_chunk/) }
           { row = ""; for (i = 1; i <= NF; i++) if (!skip[i]) row = row $i ","; print row }' "$1"
}
for f in eval.csv metrics.csv; do
  diff <(untimed "$tmp/r/straight/$f") <(untimed "$out3/$f") >/dev/null || fail "preempted and requeued: $f differs from the uninterrupted run's"
done
echo "preempt: $(grep -o 'SIGTERM at step [0-9]*' "$out3/log.txt"), requeued, resumed, same eval.csv and metrics.csv as an uninterrupted run, in $((SECONDS - t0)) s"
echo "slurm_local: ok ($((SECONDS - start)) s)"
