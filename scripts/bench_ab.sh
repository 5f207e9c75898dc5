#!/usr/bin/env bash
# Alternating A/B timing of `otql bench update` between builds: this machine drifts by 10-30 %
# between windows (BENCHMARKS.md), so a change is judged by running each build in turn, REPS
# rounds, and comparing medians from the same window, never runs from different windows.
#   scripts/bench_ab.sh [--reps N] [--threads T] [--json-dir DIR] [--dry-run] LABEL=BINARY ... [-- OVERRIDE ...]
# Each run: BINARY bench update --config configs/bench/update.yaml steps=60 warmup=10
# peers.enabled=false thread_counts=[T] OVERRIDE... --json DIR/LABEL-ROUND.json; printed per run:
# ms/step and the fraction of the best GEMM of the same run; per build: the median ms/step.
# Quiet the machine first (SIGSTOP other work): the figures are only as quiet as it is.
# Exit status: 0; 1 a run failed; 2 bad arguments.
set -uo pipefail
cd "$(dirname "$0")/.."
usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
die() { echo "bench_ab.sh: $*" >&2; exit 2; }
reps=3 threads=1 dir="" dry=0 builds=() overrides=()
while [ $# -gt 0 ]; do
  case $1 in
    --reps) reps=${2:-}; shift 2 || die "--reps needs a number" ;;
    --threads) threads=${2:-}; shift 2 || die "--threads needs a number" ;;
    --json-dir) dir=${2:-}; shift 2 || die "--json-dir needs a folder" ;;
    --dry-run) dry=1; shift ;;
    -h|--help) usage; exit 0 ;;
    --) shift; overrides=("$@"); break ;;
    -*) die "unknown option '$1'" ;;
    *=*) builds+=("$1"); shift ;;
    *) die "'$1' is not LABEL=BINARY" ;;
  esac
done
[[ $reps =~ ^[1-9][0-9]*$ ]] || die "--reps must be a positive integer, not '$reps'"
[[ $threads =~ ^[1-9][0-9]*$ ]] || die "--threads must be a positive integer, not '$threads'"
[ ${#builds[@]} -ge 1 ] || { usage >&2; die "name at least one LABEL=BINARY"; }
declare -A seen
for b in "${builds[@]}"; do
  label=${b%%=*} bin=${b#*=}
  [[ $label =~ ^[A-Za-z0-9_.-]+$ ]] || die "label '$label' (of '$b'): letters, digits, . _ - only"
  [ -z "${seen[$label]:-}" ] || die "label '$label' given twice"
  seen[$label]=1
  [ -x "$bin" ] || die "$label: '$bin' is not an executable file"
done
[ -n "$dir" ] || dir=$(mktemp -d)
mkdir -p "$dir" || die "--json-dir: cannot create '$dir'"

run_cmd() {  # label binary round
  echo "$2" bench update --config configs/bench/update.yaml steps=60 warmup=10 peers.enabled=false \
    "thread_counts=[$threads]" "${overrides[@]}" --out "$dir/$1-$3.run" --overwrite --json "$dir/$1-$3.json"
}
declare -A times
status=0
for r in $(seq "$reps"); do
  for b in "${builds[@]}"; do
    label=${b%%=*} bin=${b#*=}
    if [ $dry = 1 ]; then run_cmd "$label" "$bin" "$r"; continue; fi
    if ! "$bin" bench update --config configs/bench/update.yaml steps=60 warmup=10 peers.enabled=false \
        "thread_counts=[$threads]" "${overrides[@]}" --out "$dir/$label-$r.run" --overwrite \
        --json "$dir/$label-$r.json" > "$dir/$label-$r.txt" 2>&1; then
      echo "$label round $r: failed (see $dir/$label-$r.txt)"; status=1; continue
    fi
    line=$(/usr/bin/python3 -c '
import json, sys
row = json.load(open(sys.argv[1]))["rows"][0]
print("%.3f %.3f" % (row["ms_per_step"], row["fraction_of_best_gemm"]))' "$dir/$label-$r.json") ||
      { echo "$label round $r: no figures in $dir/$label-$r.json"; status=1; continue; }
    echo "$label round $r: ${line% *} ms/step, ${line#* } of the best GEMM"
    times[$label]="${times[$label]:-} ${line% *}"
  done
done
[ $dry = 1 ] && exit 0
for b in "${builds[@]}"; do
  label=${b%%=*}
  [ -n "${times[$label]:-}" ] || continue
  echo "$label: median $(tr ' ' '\n' <<<"${times[$label]}" | grep . | sort -g |
    awk '{ a[NR] = $1 } END { print (NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2) }') ms/step over ${reps} rounds, $threads thread(s) (JSON: $dir)"
done
exit $status
