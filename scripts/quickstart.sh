#!/usr/bin/env bash
# The main demo: the tilted two-moons study (≈ 2 min on 2 cores; --quick ≈ 20 s).
#   scripts/quickstart.sh [--out DIR] [--no-build] [--quick] [overrides...]
# By default it installs the dependencies (scripts/setup.sh), configures and builds build/, then
# runs `otql toy moons` into runs/quickstart-moons of the repository.
#   --out DIR    results there instead (a relative DIR is the caller's, not the repository's)
#   --no-build   use the existing build/otql: no setup, no configure, no build
#   --quick      a smaller study (fewer samples and steps): its figures differ from the full
#                study's (docs/method.md has those), so it checks the install, not the result
# Other arguments go to `otql toy moons` (config overrides such as toy.seed=3).
set -euo pipefail
caller=$PWD
repo=$(cd "$(dirname "$0")/.." && pwd)
out=$repo/runs/quickstart-moons build=1 quick=0 pass=()
while [ $# -gt 0 ]; do
  case $1 in
    --out) [ $# -ge 2 ] || { echo "quickstart.sh: --out needs a directory" >&2; exit 2; }
           case $2 in /*) out=$2 ;; *) out=$caller/$2 ;; esac; shift 2 ;;
    --no-build) build=0; shift ;;
    --quick) quick=1; pass+=(--quick); shift ;;
    -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) pass+=("$1"); shift ;;
  esac
done
cd "$repo"
if [ "$build" = 1 ]; then
  scripts/setup.sh
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
  cmake --build build -j"$(nproc)"
elif [ ! -x build/otql ]; then
  echo "quickstart.sh: --no-build: $repo/build/otql does not exist; build it first (scripts/quickstart.sh without --no-build)" >&2
  exit 2
fi
build/otql toy moons --config configs/toy/moons.yaml --out "$out" --overwrite "${pass[@]+"${pass[@]}"}"
echo "results: $out/results.csv, plots: $out/moons_*.png"
if [ "$quick" = 1 ]; then
  echo "note: --quick trains a smaller study; its figures (and even the order of the methods at low NFE) differ"
  echo "      from the full study's in docs/method.md. Run without --quick for the numbers the docs report."
fi
