#!/usr/bin/env bash
# A sweep: agents × tasks × seeds × override variants, J jobs in parallel on this machine
# (threads per job = cores / J, so the cores are not oversubscribed), or a Slurm job array.
#
#   scripts/sweep.sh --name NAME --agents "flow_bc otql" --tasks "pointmaze-medium-task1" \
#       [--seeds "0 1 2"] [--jobs J] [--threads T] [--set "k=v ..."] [--vary k=v1,v2 ...] \
#       [--configs 'configs/pointmaze/{maze}_{agent}.yaml'] [--slurm] [--dry-run]
#
# Runs go to runs/NAME/<task>/<agent>[/<variant>]/seed<k> (log: run.log inside). Resumable: a
# finished run (summary.json) is skipped, a killed one (checkpoints/last) resumed with
# `otql train --resume`, anything else started afresh; a run another sweep is working on
# (runs/.../.lock) is left to it, so more sweeps can share one grid. Missing point-maze datasets are
# collected first (configs/pointmaze/collect_<maze>.yaml). --slurm writes
# runs/NAME/sweep.sbatch (an array over runs/NAME/jobs.txt) and submits it when sbatch exists.
set -euo pipefail
cd "$(dirname "$0")/.."
OTQL=${OTQL:-build/otql}
name="" agents="" tasks="" seeds="0 1 2" jobs="" threads="" set_args="" configs='configs/pointmaze/{maze}_{agent}.yaml'
slurm=0 dry=0 varies=()
usage() { sed -n '2,16p' "$0"; exit 2; }
while [ $# -gt 0 ]; do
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
    --slurm) slurm=1; shift ;;
    --dry-run) dry=1; shift ;;
    --run-one) shift; break ;;  # internal: one job line (Slurm array tasks)
    -h|--help) usage ;;
    *) echo "sweep.sh: unknown argument '$1'" >&2; usage ;;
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

[ -n "$name" ] && [ -n "$agents" ] && [ -n "$tasks" ] || { echo "sweep.sh: --name, --agents and --tasks are required" >&2; usage; }
cores=$(nproc)
jobs=${jobs:-$cores}
threads=${threads:-$(( cores / jobs > 0 ? cores / jobs : 1 ))}

# Variants: the cartesian product of the --vary lists ("" = no variant).
variants=("")
for v in "${varies[@]+"${varies[@]}"}"; do
  key=${v%%=*} vals=${v#*=} next=()
  IFS=, read -ra list <<<"$vals"
  for base in "${variants[@]}"; do
    for val in "${list[@]}"; do next+=("${base:+$base }$key=$val"); done
  done
  variants=("${next[@]}")
done

dir=runs/$name
mkdir -p "$dir"
: >"$dir/jobs.txt"
for task in $tasks; do
  maze=${task#pointmaze-}; maze=${maze%-task*}
  for agent in $agents; do
    config=${configs//\{maze\}/$maze}; config=${config//\{agent\}/$agent}
    [ -f "$config" ] || { echo "sweep.sh: no config $config for $agent on $task" >&2; exit 2; }
    for variant in "${variants[@]}"; do
      vdir=$(tr ' /' '_-' <<<"$variant")
      for seed in $seeds; do
        out=$dir/$task/$agent${vdir:+/$vdir}/seed$seed
        line="$out $config $threads task=$task seed=$seed $set_args $variant"
        echo "$line" | tr -s ' ' | sed 's/ $//' >>"$dir/jobs.txt"  # xargs -L joins lines ending in a blank
      done
    done
  done
done
n=$(wc -l <"$dir/jobs.txt")
echo "sweep $name: $n runs, $jobs parallel x $threads threads (jobs: $dir/jobs.txt)"
[ "$dry" = 1 ] && { cat "$dir/jobs.txt"; exit 0; }

# Datasets the configs name, collected when missing.
for task in $tasks; do
  maze=${task#pointmaze-}; maze=${maze%-task*}
  data=datasets/pointmaze-$maze-navigate.h5
  if [ ! -f "$data" ] && [ -f "configs/pointmaze/collect_$maze.yaml" ]; then
    "$OTQL" collect --config "configs/pointmaze/collect_$maze.yaml" --out "runs/collect-$maze" --overwrite
  fi
done

if [ "$slurm" = 1 ]; then
  cat >"$dir/sweep.sbatch" <<SB
#!/usr/bin/env bash
#SBATCH --job-name=otql-$name
#SBATCH --array=0-$((n - 1))%$jobs
#SBATCH --cpus-per-task=$threads
#SBATCH --output=$dir/slurm-%A_%a.out
cd "$PWD"
line=\$(sed -n "\$((SLURM_ARRAY_TASK_ID + 1))p" "$dir/jobs.txt")
exec bash scripts/sweep.sh --run-one \$line
SB
  if command -v sbatch >/dev/null; then sbatch "$dir/sweep.sbatch"; else echo "no sbatch here: wrote $dir/sweep.sbatch"; fi
  exit 0
fi
export OTQL
export -f run_one
status=0
# xargs reads a private copy: another sweep into the same directory rewrites jobs.txt.
mine=$(mktemp "$dir/.jobs.XXXXXX")
cp "$dir/jobs.txt" "$mine"
xargs -P "$jobs" -L 1 bash -c 'run_one "$@"' _ <"$mine" || status=$?
rm -f "$mine"
exit $status
