#!/usr/bin/env bash
# A sweep: agents × tasks × seeds × override variants, J jobs in parallel on this machine, or a
# Slurm job array. `scripts/sweep.sh --help` describes the options.
set -euo pipefail
caller=$PWD  # relative paths on the command line are the caller's (resolved below)
cd "$(dirname "$0")/.."
OTQL=${OTQL:-build/otql}
name="" agents="" tasks="" seeds="0 1 2" jobs="" threads="" set_args="" collect_args=""
configs='configs/pointmaze/{maze}_{agent}.yaml' root=runs archive=docs/results
slurm=0 dry=0 varies=() configs_given=0
partition="" time_limit="" mem="" account="" qos="" array_limit="" sbatch_args="" requeue=0 grace=120

usage() {
  cat <<'EOF'
usage: scripts/sweep.sh --name NAME --agents "A1 A2 ..." --tasks "T1 T2 ..." [options]

Runs `otql train` for every agent x task x seed x --vary variant, J jobs in parallel with
cores/J threads each (or as a Slurm array), into ROOT/NAME/<task>/<agent>[/<variant>]/seed<k>
(run.log inside). Resumable: a finished run (summary.json) is skipped, a killed one
(checkpoints/last) resumed with `otql train --resume`, anything else started afresh; a run
another sweep is working on (its .lock) is left to it, so several sweeps can share one grid.
A run archived by scripts/archive_results (ARCHIVE/NAME/<task>/<agent>/.../summary.json, as an
earlier session left it) counts as finished too: runs/ does not survive a new checkout.

required:
  --name NAME          the sweep's folder under ROOT
  --agents "A ..."     agent names (otql list agents)
  --tasks "T ..."      task names (pointmaze-medium-task1, cube-double-task1, ...)
options:
  --seeds "S ..."      seeds (default "0 1 2")
  --jobs J             runs in parallel (default: the number of cores)
  --threads T          threads per run (default: cores / J, at least 1)
  --set "k=v ..."      overrides passed to every run (e.g. "runner.steps=20000"); {seed} and
                       {task} in a value become the run's (a base checkpoint per seed:
                       "agent.base_checkpoint=runs/S/T/flow_bc/seed{seed}/checkpoints/last")
  --vary k=v1,v2       one variant per value, in a folder k=v1, ... (repeatable: the cartesian
                       product, folders k=v1_k2=w1)
  --configs PATTERN    config file per run (default 'configs/pointmaze/{maze}_{agent}.yaml');
                       {agent} = the agent, {task} = the task name, {maze} = the task name
                       without "pointmaze-" and its "-taskK" suffix (medium, cube-double)
  --root DIR           where the sweep folder goes (default runs): DIR/NAME/...
  --archive DIR        finished runs archived here are skipped (default docs/results; the
                       same relative path below DIR as below ROOT)
  --no-archive         ignore the archive: run what ROOT lacks
  --collect-set "k=v ..."  overrides for datasets the sweep collects (e.g. "episodes=100")
  --slurm              write ROOT/NAME/sweep.sbatch (an array whose job lines are copied into the script at submission) and
                       submit it when sbatch exists; with it:
    --partition P, --time T, --mem M, --account A, --qos Q   the sbatch options of the same names
    --array-limit N    tasks running at once (the array's %N; default --jobs)
    --sbatch-args "…"  more sbatch options, one #SBATCH line each (e.g. "--gres=gpu:1 --constraint=zen4")
    --requeue          requeue preempted tasks: sbatch --requeue, and SIGTERM to the runs --grace
                       seconds before the time limit (--signal); a run checkpoints on SIGTERM and
                       its requeued task resumes it (otql train --resume)
    --grace S          seconds between that SIGTERM and the limit (default 120)
  --dry-run            print the runs and the datasets they need; run and collect nothing
  -h, --help           this text

Datasets: each run's dataset is the last dataset.path in --set/--vary, else the one its config
(or the config's bases) names. Before any run starts, a missing point-maze dataset is collected
into exactly that path (`otql collect --config configs/pointmaze/collect_<maze>.yaml
path=FILE`, run folder ROOT/collect-<file name>); with --set "dataset.path=FILE" nothing is
written to datasets/. Any other missing dataset stops the sweep (exit 2) with a message naming
the file and the collect command. Relative paths given here (--root, --archive, --configs, and
the path values of --set/--vary: dataset.path, dataset.extra_paths, agent.base_checkpoint,
vla.backbone, runner.rounds.save_rollouts) are relative to the directory sweep.sh is called from;
the runs execute in the repository root with those paths made absolute. The default --configs
and --archive are the repository's.
Exit status: 0 all runs done, 1 a run failed (see its run.log), 2 bad arguments or inputs.
EOF
}
bad() { echo "sweep.sh: $*" >&2; usage >&2; exit 2; }
need_value() { [ $# -ge 2 ] || bad "option $1 needs a value"; }
while [ $# -gt 0 ]; do
  case $1 in
    --name|--agents|--tasks|--seeds|--jobs|--threads|--set|--vary|--configs|--root|--archive|--collect-set|\
    --partition|--time|--mem|--account|--qos|--array-limit|--sbatch-args|--grace) need_value "$@" ;;
  esac
  case $1 in
    --name) name=$2; shift 2 ;;
    --agents) agents=$2; shift 2 ;;
    --tasks) tasks=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --set) set_args=$2; shift 2 ;;
    --vary) varies+=("$2"); shift 2 ;;
    --configs) configs=$2; configs_given=1; shift 2 ;;
    --root) root=$2; shift 2 ;;
    --archive) archive=$2; shift 2 ;;
    --no-archive) archive=""; shift ;;
    --collect-set) collect_args=$2; shift 2 ;;
    --slurm) slurm=1; shift ;;
    --partition) partition=$2; shift 2 ;;
    --time) time_limit=$2; shift 2 ;;
    --mem) mem=$2; shift 2 ;;
    --account) account=$2; shift 2 ;;
    --qos) qos=$2; shift 2 ;;
    --array-limit) array_limit=$2; shift 2 ;;
    --sbatch-args) sbatch_args=$2; shift 2 ;;
    --requeue) requeue=1; shift ;;
    --grace) grace=$2; shift 2 ;;
    --dry-run) dry=1; shift ;;
    --run-one) shift; break ;;  # internal: one job line (Slurm array tasks)
    -h|--help) usage; exit 0 ;;
    *) bad "unknown argument '$1'" ;;
  esac
done

# Relative paths on the command line are the caller's: made absolute before anything runs here.
abs_path() { case $1 in /*|"") printf '%s' "$1" ;; *) printf '%s/%s' "$caller" "$1" ;; esac; }
# key=value tokens whose key names a file: the value resolved (a list value [a,b]: each item).
abs_tokens() {
  local out="" tok key val
  for tok in $1; do
    key=${tok%%=*} val=${tok#*=}
    case $key in
      dataset.path|agent.base_checkpoint|vla.backbone|runner.rounds.save_rollouts) tok="$key=$(abs_path "$val")" ;;
      dataset.extra_paths)
        val=${val#[}; val=${val%]}
        local items="" it
        IFS=, read -ra parts <<<"$val"
        for it in "${parts[@]}"; do items+="${items:+,}$(abs_path "$it")"; done
        tok="$key=[$items]" ;;
    esac
    out+="${out:+ }$tok"
  done
  printf '%s' "$out"
}
if [ "$caller" != "$PWD" ]; then
  root=$(abs_path "$root")
  [ -z "$archive" ] || [ "$archive" = docs/results ] || archive=$(abs_path "$archive")
  [ "$configs_given" = 0 ] || configs=$(abs_path "$configs")
  set_args=$(abs_tokens "$set_args")
  for i in "${!varies[@]}"; do
    v=${varies[$i]} k=${varies[$i]%%=*}
    case $k in
      dataset.path|agent.base_checkpoint|vla.backbone|runner.rounds.save_rollouts)
        vals=${v#*=} new=""
        IFS=, read -ra parts <<<"$vals"
        for it in "${parts[@]}"; do new+="${new:+,}$(abs_path "$it")"; done
        varies[$i]="$k=$new" ;;
    esac
  done
fi
[ -z "$array_limit" ] || [[ $array_limit =~ ^[1-9][0-9]*$ ]] || bad "--array-limit takes a positive integer, not '$array_limit'"
[[ $grace =~ ^[0-9]+$ ]] || bad "--grace takes seconds (an integer), not '$grace'"

# One job: "out config threads overrides..."
run_one() {
  local out=$1 config=$2 threads=$3
  shift 3
  if [ -f "$out/summary.json" ]; then echo "skip  $out (finished)"; return 0; fi
  mkdir -p "$out"
  # A lock per run, so that several sweeps (or array tasks) can work through one grid; a
  # lock whose process is gone (killed sweep) is taken over.
  if ! mkdir "$out/.lock" 2>/dev/null; then
    local holder
    holder=$(cat "$out/.lock/pid" 2>/dev/null || echo "")
    if [ -n "$holder" ] && kill -0 "$holder" 2>/dev/null; then echo "busy  $out (pid $holder)"; return 0; fi
  fi
  echo $$ >"$out/.lock/pid"
  trap 'rm -rf "$out/.lock"' RETURN
  local cmd
  if [ -f "$out/checkpoints/last" ]; then
    cmd=("$OTQL" train --resume --out "$out")
  else
    cmd=("$OTQL" train --config "$config" --out "$out" --overwrite "$@" "threads=$threads")
  fi
  # In the background, so that a SIGTERM (Slurm's --signal=B:TERM before the time limit, or a
  # preemption) or SIGINT reaching this shell is passed on: otql checkpoints and stops (143/130).
  "${cmd[@]}" >>"$out/run.log" 2>&1 &
  local child=$! rc=0
  trap 'kill -TERM $child 2>/dev/null' TERM
  trap 'kill -INT $child 2>/dev/null' INT
  wait "$child" || rc=$?
  while kill -0 "$child" 2>/dev/null; do rc=0; wait "$child" || rc=$?; done  # a signal interrupted wait
  trap - TERM INT
  if [ "$rc" = 0 ]; then echo "done  $out"; return 0; fi
  if [ "$rc" = 143 ] || [ "$rc" = 130 ]; then
    echo "stopped $out (signal; checkpointed: the next sweep.sh, or a requeued task, resumes it)"
    return "$rc"
  fi
  echo "FAILED $out (see $out/run.log)"
  return 1
}
if [ "${1:-}" != "" ] && [ -z "$name" ]; then run_one "$@"; exit $?; fi

[ -n "$name" ] && [ -n "$agents" ] && [ -n "$tasks" ] || bad "--name, --agents and --tasks are required"
[ -n "$root" ] || bad "--root needs a directory"
case $name in */*|.|..) bad "--name must be a plain folder name, not '$name'" ;; esac
for v in "$jobs" "$threads"; do
  [ -z "$v" ] || [[ $v =~ ^[1-9][0-9]*$ ]] || bad "--jobs and --threads take a positive integer, not '$v'"
done
cores=$(nproc)
jobs=${jobs:-$cores}
threads=${threads:-$(( cores / jobs > 0 ? cores / jobs : 1 ))}

# Variants: the cartesian product of the --vary lists ("" = no variant).
variants=("")
for v in "${varies[@]+"${varies[@]}"}"; do
  [[ $v == ?*=?* ]] || bad "--vary takes key=v1,v2,..., not '$v'"
  key=${v%%=*} vals=${v#*=} next=()
  IFS=, read -ra list <<<"$vals"
  for base in "${variants[@]}"; do
    for val in "${list[@]}"; do next+=("${base:+$base }$key=$val"); done
  done
  variants=("${next[@]}")
done

# dataset.path that a config sets, itself or through its bases (a later base wins over an
# earlier one, the file over its bases); empty if none does.
config_dataset() {
  local file=$1 depth=${2:-0} p b i
  [ -f "$file" ] && [ "$depth" -lt 16 ] || return 0
  p=$(awk '/^dataset:[ \t]*(#.*)?$/ {d = 1; next}
           /^[^ \t#]/ {d = 0}
           d && /^[ \t]+path:/ {sub(/^[ \t]+path:[ \t]*/, ""); sub(/[ \t]+#.*$/, ""); gsub(/^["\047]|["\047]$/, "");
                                print; exit}' "$file")
  if [ -n "$p" ]; then  # relative to the config file's folder, as otql reads it
    case $p in /*) echo "$p" ;; *) realpath -m "$(dirname "$file")/$p" ;; esac
    return 0
  fi
  b=$(awk '/^base:/ {sub(/^base:[ \t]*/, ""); sub(/[ \t]+#.*$/, ""); gsub(/[][,"\047]/, " "); print; exit}' "$file")
  read -ra b <<<"$b"
  for ((i = ${#b[@]} - 1; i >= 0; i--)); do
    p=$(config_dataset "$(dirname "$file")/${b[i]}" $((depth + 1)))
    if [ -n "$p" ]; then echo "$p"; return 0; fi
  done
}
# The last dataset.path=... among the words of $1 (empty if none).
override_dataset() {
  local w p=""
  for w in $1; do case $w in dataset.path=?*) p=${w#dataset.path=} ;; esac; done
  echo "$p"
}

dir=$root/$name
mkdir -p "$dir"
# This sweep's job list is private from the start: several sweeps into one folder (sharing the
# grid through the run locks) must never read each other's half-written lists. jobs.txt gets a
# copy (written atomically) for the user.
list=$(mktemp "$dir/.jobs.XXXXXX")
trap 'rm -f "$list"' EXIT
declare -A data_task=() data_from=()  # dataset file -> a task that reads it, and who named it
archived=0
for task in $tasks; do
  maze=${task#pointmaze-}; maze=${maze%-task*}
  for agent in $agents; do
    config=${configs//\{task\}/$task}; config=${config//\{maze\}/$maze}; config=${config//\{agent\}/$agent}
    [ -f "$config" ] || {
      echo "sweep.sh: no config $config for $agent on $task" >&2
      [ "$caller" = "$PWD" ] || [ "$configs_given" = 0 ] ||
        echo "sweep.sh: (a relative --configs is relative to where sweep.sh is called from, $caller; the repository's configs are under $PWD/configs)" >&2
      exit 2
    }
    for variant in "${variants[@]}"; do
      vdir=$(tr ' /' '_-' <<<"$variant")
      pending=()
      for seed in $seeds; do
        out=$dir/$task/$agent${vdir:+/$vdir}/seed$seed
        kept=${archive:+$archive/$name/$task/$agent${vdir:+/$vdir}/seed$seed}
        if [ -n "$kept" ] && [ -f "$kept/summary.json" ] && [ ! -f "$out/summary.json" ]; then
          echo "archived  $out ($kept)"; archived=$((archived + 1)); continue
        fi
        pending+=("$seed")
      done
      [ ${#pending[@]} -gt 0 ] || continue  # nothing to run: its dataset is not needed either
      data=$(override_dataset "$set_args $variant") from="--set/--vary dataset.path"
      data=${data//\{task\}/$task}  # the per-run value the run will read ({seed} is not a dataset's)
      [ -n "$data" ] || { data=$(config_dataset "$config"); from=$config; }
      if [ -n "$data" ]; then
        prev=${data_task[$data]:-}
        if [ ! -f "$data" ] && [ -n "$prev" ] && [ "${prev%-task*}" != "${task%-task*}" ]; then
          echo "sweep.sh: the missing dataset $data is named for two tasks of different families ($prev, $task)" >&2
          exit 2
        fi
        data_task[$data]=$task data_from[$data]=$from
      fi
      for seed in "${pending[@]}"; do
        out=$dir/$task/$agent${vdir:+/$vdir}/seed$seed
        line="$out $config $threads task=$task seed=$seed $set_args $variant"
        line=${line//\{seed\}/$seed}; line=${line//\{task\}/$task}  # per-run values in --set/--vary
        echo "$line" | tr -s ' ' | sed 's/ $//' >>"$list"  # xargs -L joins lines ending in a blank
      done
    done
  done
done
cp "$list" "$list.txt" && mv -f "$list.txt" "$dir/jobs.txt"
n=$(wc -l <"$list")
echo "sweep $name: $n runs, $jobs parallel x $threads threads (jobs: $dir/jobs.txt)${archive:+; $archived already in $archive}"
[ "$dry" = 1 ] && cat "$list"

# Datasets: present, collected (point mazes) or missing (stop before any run).
collects=()
mapfile -t needed < <(for d in "${!data_task[@]}"; do echo "$d"; done | sort)
for data in "${needed[@]+"${needed[@]}"}"; do
  task=${data_task[$data]}
  if [ -f "$data" ]; then echo "dataset $data: present"; continue; fi
  maze=${task#pointmaze-}; maze=${maze%-task*}
  if [ "${task#pointmaze-}" != "$task" ] && [ -f "configs/pointmaze/collect_$maze.yaml" ]; then
    stem=$(basename "$data"); stem=${stem%.h5}
    cmd="$OTQL collect --config configs/pointmaze/collect_$maze.yaml --out $root/collect-$stem --overwrite path=$data"
    cmd=$(echo "$cmd $collect_args" | tr -s ' ' | sed 's/ $//')
    echo "dataset $data: missing, $([ "$dry" = 1 ] && echo "would collect" || echo collecting): $cmd"
    collects+=("$cmd")
  else
    # The family's play config first (its noisy and demos configs sort before or after it).
    hint=""
    for c in configs/manip/collect_"$maze"_play.yaml configs/manip/collect_"$maze"_*.yaml configs/pointmaze/collect_"$maze".yaml; do
      if [ -f "$c" ]; then hint=$c; break; fi
    done
    echo "sweep.sh: dataset $data (from ${data_from[$data]}, for $task) does not exist; collect it first:" \
      "$OTQL collect --config ${hint:-<collect config of $task>} path=$data" >&2
    exit 2
  fi
done
[ "$dry" = 1 ] && exit 0
for cmd in "${collects[@]+"${collects[@]}"}"; do
  read -ra c <<<"$cmd"
  "${c[@]}" || { echo "sweep.sh: collecting failed: $cmd" >&2; exit 1; }
done

# The optional #SBATCH lines of --partition, --time, --mem, --account, --qos, --requeue, --sbatch-args.
sbatch_lines() {
  [ -z "$partition" ] || echo "#SBATCH --partition=$partition"
  [ -z "$time_limit" ] || echo "#SBATCH --time=$time_limit"
  [ -z "$mem" ] || echo "#SBATCH --mem=$mem"
  [ -z "$account" ] || echo "#SBATCH --account=$account"
  [ -z "$qos" ] || echo "#SBATCH --qos=$qos"
  if [ "$requeue" = 1 ]; then
    echo "#SBATCH --requeue"
    echo "#SBATCH --open-mode=append"
    echo "#SBATCH --signal=B:TERM@$grace"
  fi
  local a
  for a in $sbatch_args; do echo "#SBATCH $a"; done
}
if [ "$slurm" = 1 ]; then
  # The job lines and the binary go into the script, which sbatch copies at submission: a later
  # sweep.sh into this folder (even --dry-run) rewrites jobs.txt while tasks still wait, and a
  # site's --export=NONE (SBATCH_EXPORT) would drop OTQL from the environment.
  cat >"$dir/sweep.sbatch" <<SB
#!/usr/bin/env bash
#SBATCH --job-name=otql-$name
#SBATCH --array=0-$((n - 1))%${array_limit:-$jobs}
#SBATCH --cpus-per-task=$threads
#SBATCH --output=$dir/slurm-%A_%a.out
$(sbatch_lines)
cd $(printf %q "$PWD")
export OTQL=$(printf %q "$OTQL")
mapfile -t lines <<'JOBS'
$(cat "$list")
JOBS
exec bash scripts/sweep.sh --run-one \${lines[SLURM_ARRAY_TASK_ID]}
SB
  if ! command -v sbatch >/dev/null; then echo "no sbatch here: wrote $dir/sweep.sbatch"; exit 0; fi
  if ! out=$(sbatch "$dir/sweep.sbatch" 2>&1); then
    echo "sweep.sh: sbatch refused $dir/sweep.sbatch: $out" >&2
    echo "sweep.sh: (check --partition, --account, --qos, --time, --mem and --sbatch-args against the cluster: sinfo, sacctmgr show assoc)" >&2
    exit 2
  fi
  echo "$out"
  exit 0
fi
export OTQL
export -f run_one
status=0
xargs -P "$jobs" -L 1 bash -c 'run_one "$@"' _ <"$list" || status=1  # xargs says 123 when a run failed
exit $status
