#!/usr/bin/env bash
# A sweep: agents × tasks × seeds × override variants, J jobs in parallel on this machine, or a
# Slurm job array. `scripts/sweep.sh --help` describes the options.
set -euo pipefail
cd "$(dirname "$0")/.."
OTQL=${OTQL:-build/otql}
name="" agents="" tasks="" seeds="0 1 2" jobs="" threads="" set_args="" collect_args=""
configs='configs/pointmaze/{maze}_{agent}.yaml' root=runs archive=docs/results
slurm=0 dry=0 varies=()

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
                       submit it when sbatch exists
  --dry-run            print the runs and the datasets they need; run and collect nothing
  -h, --help           this text

Datasets: each run's dataset is the last dataset.path in --set/--vary, else the one its config
(or the config's bases) names. Before any run starts, a missing point-maze dataset is collected
into exactly that path (`otql collect --config configs/pointmaze/collect_<maze>.yaml
path=FILE`, run folder ROOT/collect-<file name>); with --set "dataset.path=FILE" nothing is
written to datasets/. Any other missing dataset stops the sweep (exit 2) with a message naming
the file and the collect command. Relative paths (--root, --configs, dataset paths) are
relative to the repository root, where the runs execute.
Exit status: 0 all runs done, 1 a run failed (see its run.log), 2 bad arguments or inputs.
EOF
}
bad() { echo "sweep.sh: $*" >&2; usage >&2; exit 2; }
need_value() { [ $# -ge 2 ] || bad "option $1 needs a value"; }
while [ $# -gt 0 ]; do
  case $1 in
    --name|--agents|--tasks|--seeds|--jobs|--threads|--set|--vary|--configs|--root|--archive|--collect-set) need_value "$@" ;;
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
    --configs) configs=$2; shift 2 ;;
    --root) root=$2; shift 2 ;;
    --archive) archive=$2; shift 2 ;;
    --no-archive) archive=""; shift ;;
    --collect-set) collect_args=$2; shift 2 ;;
    --slurm) slurm=1; shift ;;
    --dry-run) dry=1; shift ;;
    --run-one) shift; break ;;  # internal: one job line (Slurm array tasks)
    -h|--help) usage; exit 0 ;;
    *) bad "unknown argument '$1'" ;;
  esac
done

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
  if "${cmd[@]}" >>"$out/run.log" 2>&1; then echo "done  $out"; else echo "FAILED $out (see $out/run.log)"; return 1; fi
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
  if [ -n "$p" ]; then echo "$p"; return 0; fi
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
    [ -f "$config" ] || { echo "sweep.sh: no config $config for $agent on $task" >&2; exit 2; }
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

if [ "$slurm" = 1 ]; then
  # The job lines and the binary go into the script, which sbatch copies at submission: a later
  # sweep.sh into this folder (even --dry-run) rewrites jobs.txt while tasks still wait, and a
  # site's --export=NONE (SBATCH_EXPORT) would drop OTQL from the environment.
  cat >"$dir/sweep.sbatch" <<SB
#!/usr/bin/env bash
#SBATCH --job-name=otql-$name
#SBATCH --array=0-$((n - 1))%$jobs
#SBATCH --cpus-per-task=$threads
#SBATCH --output=$dir/slurm-%A_%a.out
cd $(printf %q "$PWD")
export OTQL=$(printf %q "$OTQL")
mapfile -t lines <<'JOBS'
$(cat "$list")
JOBS
exec bash scripts/sweep.sh --run-one \${lines[SLURM_ARRAY_TASK_ID]}
SB
  if command -v sbatch >/dev/null; then sbatch "$dir/sweep.sbatch"; else echo "no sbatch here: wrote $dir/sweep.sbatch"; fi
  exit 0
fi
export OTQL
export -f run_one
status=0
xargs -P "$jobs" -L 1 bash -c 'run_one "$@"' _ <"$list" || status=1  # xargs says 123 when a run failed
exit $status
