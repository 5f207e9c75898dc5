#!/usr/bin/env bash
# Inference sweep of trained policies: every run directory is re-evaluated (`otql eval`, the
# run's own evaluation seed and episode count) at each NFE and each best-of-N count, one CSV
# row per run, NFE and N. Training is untouched: this measures how a policy trained at one
# setting behaves when integrated with fewer or more Euler steps, or ranked over more samples.
#   scripts/nfe_eval.sh --out FILE.csv [--nfes "1 2 3 5 10"] [--num-samples "1 5 32"]
#                       [--checkpoint NAME] [--episodes N] RUN_DIR...
# --num-samples: best-of-N counts (default: the run's own agent.num_samples; the CSV's
# num_samples column is then empty). --checkpoint: a name in each run's checkpoints/ (default:
# checkpoints/last). Each cell is kept in FILE.cells/ as it finishes, so a killed sweep run
# again with the same arguments evaluates only what is missing.
# Exit status: 0 done, 1 an evaluation failed (its output is shown), 2 bad arguments.
set -euo pipefail
cd "$(dirname "$0")/.."
OTQL=${OTQL:-build/otql}
out="" nfes="1 2 3 5 10" samples="" checkpoint="" episodes=""
usage() { sed -n 2,11p "$0" | sed 's/^# \{0,1\}//'; }
runs=()
while [ $# -gt 0 ]; do
  case $1 in
    --out) out=${2:?--out needs a file}; shift 2 ;;
    --nfes) nfes=${2:?--nfes needs values}; shift 2 ;;
    --num-samples) samples=${2:?--num-samples needs values}; shift 2 ;;
    --checkpoint) checkpoint=${2:?--checkpoint needs a name}; shift 2 ;;
    --episodes) episodes=${2:?--episodes needs a number}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "nfe_eval.sh: unknown option $1" >&2; usage >&2; exit 2 ;;
    *) runs+=("$1"); shift ;;
  esac
done
[ -n "$out" ] && [ ${#runs[@]} -gt 0 ] || { usage >&2; exit 2; }
for r in "${runs[@]}"; do
  [ -f "$r/config.yaml" ] || { echo "nfe_eval.sh: $r is not a run directory (no config.yaml)" >&2; exit 2; }
  [ -z "$checkpoint" ] || [ -f "$r/checkpoints/$checkpoint" ] ||
    { echo "nfe_eval.sh: --checkpoint: $r/checkpoints/$checkpoint does not exist" >&2; exit 2; }
done
for k in $nfes; do [[ $k =~ ^[1-9][0-9]*$ ]] || { echo "nfe_eval.sh: --nfes: '$k' is not a positive integer" >&2; exit 2; }; done
for n in $samples; do [[ $n =~ ^[1-9][0-9]*$ ]] || { echo "nfe_eval.sh: --num-samples: '$n' is not a positive integer" >&2; exit 2; }; done
[ -z "$episodes" ] || [[ $episodes =~ ^[1-9][0-9]*$ ]] || { echo "nfe_eval.sh: --episodes: '$episodes' is not a positive integer" >&2; exit 2; }
[[ $checkpoint != */* ]] || { echo "nfe_eval.sh: --checkpoint takes a name in checkpoints/, not a path" >&2; exit 2; }
cells="$out.cells"
mkdir -p "$cells"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
list="$tmp/cells.txt"
: >"$list"
for r in "${runs[@]}"; do
  for k in $nfes; do
    for n in ${samples:-own}; do
      # One file per cell, named by everything that defines it (the run's path with / as ~).
      cell="$cells/${r//\//\~}_${checkpoint:-last}_nfe$k"_n$n"_ep${episodes:-own}.json"
      echo "$cell" >>"$list"
      if [ -f "$cell" ]; then echo "kept $cell"; continue; fi
      args=(eval --run "$r" --nfe "$k" --json "$tmp/cell.json")
      [ "$n" = own ] || args+=(--num-samples "$n")
      [ -z "$checkpoint" ] || args+=(--checkpoint "$checkpoint")
      [ -z "$episodes" ] || args+=(--episodes "$episodes")
      "$OTQL" "${args[@]}" >"$tmp/cell.log" 2>&1 ||
        { cat "$tmp/cell.log" >&2; echo "nfe_eval.sh: evaluating $r at NFE $k, N $n failed" >&2; exit 1; }
      grep -m1 " success " "$tmp/cell.log" || true
      mv "$tmp/cell.json" "$cell"   # whole or absent: a killed evaluation leaves no cell
    done
  done
done
/usr/bin/python3 - "$list" "$out" "${checkpoint:-last}" <<'P'
import json, os, sys
listing, out, checkpoint = sys.argv[1:4]
cols = ["run", "task", "agent", "nfe", "episodes", "success_rate", "mean_return", "mean_length",
        "nfe_per_action", "ms_per_chunk", "num_samples", "progress", "checkpoint"]
lines = [",".join(cols)]
cells = [l.strip() for l in open(listing) if l.strip()]
for cell in cells:
    for r in json.load(open(cell))["rows"]:
        r["checkpoint"] = checkpoint
        lines.append(",".join(str(r.get(c, "")) for c in cols))
tmp_out = f"{out}.tmp.{os.getpid()}"
with open(tmp_out, "w") as f:
    f.write("\n".join(lines) + "\n")
os.replace(tmp_out, out)
print(f"wrote {out} ({len(lines) - 1} rows)")
P
