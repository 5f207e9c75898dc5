#!/usr/bin/env bash
# Sets up, builds and runs the main demo: the tilted two-moons study (~2 min on 2 cores;
# pass --quick for a < 1 minute run). Results land in runs/quickstart-moons/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
build/otql toy moons --config configs/toy/moons.yaml --out runs/quickstart-moons --overwrite "$@"
echo "results: runs/quickstart-moons/results.csv, plots: runs/quickstart-moons/moons_*.png"
