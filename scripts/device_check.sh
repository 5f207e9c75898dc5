#!/usr/bin/env bash
# GPU readiness check, for a machine with an NVIDIA GPU and a PyTorch installation but no
# network: builds otql against the CUDA LibTorch inside PyTorch (torch.utils.cmake_prefix_path),
# with the other libraries from Debian packages unpacked into a folder (scripts/fetch_debs.sh
# downloads them beforehand), runs the tests, then `otql bench update/act/sinkhorn` on
# device=cuda. Figures go to $OUT (or device-check/) as JSON.
#   scripts/device_check.sh [DEBS_DIR]     (default: debs/)
set -euo pipefail
cd "$(dirname "$0")/.."
debs=${1:-debs}
out=${OUT:-device-check}
mkdir -p "$out"
py=${PYTHON:-python3}
nvidia-smi -L | tee "$out/gpu.txt" || { echo "device_check.sh: no GPU (nvidia-smi failed)"; exit 1; }
torch_prefix=$($py -c 'import torch; print(torch.utils.cmake_prefix_path)')
abi=$($py -c 'import torch; print(int(torch._C._GLIBCXX_USE_CXX11_ABI))')
$py -c 'import torch; print("torch", torch.__version__, "cuda", torch.version.cuda, "available", torch.cuda.is_available())' |
  tee "$out/torch.txt"
if [ "$abi" != 1 ]; then
  # Debian's C++ libraries (yaml-cpp, spdlog, fmt) use the C++11 ABI; a pre-C++11-ABI LibTorch
  # cannot link with them.
  echo "device_check.sh: this PyTorch is built with _GLIBCXX_USE_CXX11_ABI=0; Debian's C++ libraries need 1" | tee "$out/abi.txt"
  exit 1
fi
prefix=$PWD/build-cuda/sysroot
mkdir -p "$prefix"
for d in "$debs"/*.deb; do dpkg-deb -x "$d" "$prefix"; done
export CMAKE_PREFIX_PATH="$torch_prefix;$prefix/usr;$prefix/usr/lib/x86_64-linux-gnu/cmake"
export LD_LIBRARY_PATH="$prefix/usr/lib/x86_64-linux-gnu:${LD_LIBRARY_PATH:-}"
export CPATH="$prefix/usr/include:${CPATH:-}"
cmake -S . -B build-cuda -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$CMAKE_PREFIX_PATH" \
  -DCAFFE2_USE_CUDNN=ON 2>&1 | tail -20 | tee "$out/configure.txt"
time cmake --build build-cuda -j "$(nproc)" 2>&1 | tail -20 | tee "$out/build.txt"
(cd build-cuda && ctest -j "$(nproc)" --output-on-failure 2>&1 | tail -30) | tee "$out/tests.txt"
b=build-cuda/otql
$b bench update --config configs/bench/update.yaml device=cuda thread_counts=[1] --out "$out/update" --overwrite \
  --json "$out/bench_update.json" | tee "$out/bench_update.txt"
$b bench act --config configs/bench/act.yaml device=cuda --out "$out/act" --overwrite --json "$out/bench_act.json" |
  tee "$out/bench_act.txt"
$b bench sinkhorn --config configs/bench/sinkhorn.yaml device=cuda pot=false --out "$out/sinkhorn" --overwrite \
  --json "$out/bench_sinkhorn.json" | tee "$out/bench_sinkhorn.txt"
echo "device_check.sh: done; results in $out"
