#!/usr/bin/env bash
# Inference-NFE sweep of trained policies: every run directory is re-evaluated (`otql eval`,
# the run's own evaluation seed and episode count, its last checkpoint) at each NFE, and one
# CSV row per run and NFE is written. Training is untouched: this measures how a policy
# trained at one NFE behaves when integrated with fewer or more Euler steps.
#   scripts/nfe_eval.sh --out FILE.csv [--nfes "1 2 3 5 10"] [--episodes N] RUN_DIR...
# Exit status: 0 done, 1 an evaluation failed (its output is shown), 2 bad arguments.
set -euo pipefail
cd "$(dirname "$0")/.."
OTQL=${OTQL:-build/otql}
out="" nfes="1 2 3 5 10" episodes=""
usage() { sed -n 2,7p "$0" | sed 's/^# \{0,1\}//'; }
runs=()
while [ $# -gt 0 ]; do
  case $1 in
    --out) out=${2:?--out needs a file}; shift 2 ;;
    --nfes) nfes=${2:?--nfes needs values}; shift 2 ;;
    --episodes) episodes=${2:?--episodes needs a number}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "nfe_eval.sh: unknown option $1" >&2; usage >&2; exit 2 ;;
    *) runs+=("$1"); shift ;;
  esac
done
[ -n "$out" ] && [ ${#runs[@]} -gt 0 ] || { usage >&2; exit 2; }
for r in "${runs[@]}"; do [ -f "$r/config.yaml" ] || { echo "nfe_eval.sh: $r is not a run directory (no config.yaml)" >&2; exit 2; }; done
for k in $nfes; do [[ $k =~ ^[1-9][0-9]*$ ]] || { echo "nfe_eval.sh: --nfes: '$k' is not a positive integer" >&2; exit 2; }; done
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
i=0
for r in "${runs[@]}"; do
  for k in $nfes; do
    i=$((i + 1))
    "$OTQL" eval --run "$r" --nfe "$k" ${episodes:+--episodes "$episodes"} --json "$tmp/$i.json" >"$tmp/$i.log" 2>&1 ||
      { cat "$tmp/$i.log" >&2; echo "nfe_eval.sh: evaluating $r at NFE $k failed" >&2; exit 1; }
    grep -m1 " success " "$tmp/$i.log" || true
  done
done
/usr/bin/python3 - "$tmp" "$out" "$i" <<'P'
import json, os, sys
tmp, out, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
cols = ["run", "task", "agent", "nfe", "episodes", "success_rate", "mean_return", "mean_length", "nfe_per_action", "ms_per_chunk"]
lines = [",".join(cols)]
for i in range(1, n + 1):
    rows = json.load(open(os.path.join(tmp, f"{i}.json")))["rows"]
    for r in rows:
        lines.append(",".join(str(r.get(c, "")) for c in cols))
tmp_out = f"{out}.tmp.{os.getpid()}"
with open(tmp_out, "w") as f:
    f.write("\n".join(lines) + "\n")
os.replace(tmp_out, out)
print(f"wrote {out} ({n} rows)")
P
