#!/usr/bin/env bash
# Installs every build/run dependency of otql from Debian bookworm packages.
# Idempotent and non-interactive: only missing packages are installed.
set -euo pipefail

PKGS=(
  build-essential cmake ninja-build pkg-config git
  libtorch-dev            # LibTorch 1.13 (CPU)
  libopenblas0-openmp     # fast BLAS for LibTorch (reference BLAS is ~8x slower), on LibTorch's OpenMP threads
  libmujoco-dev libqhull-dev  # MuJoCo 2.2; its CMake config needs qhull's headers
  libyaml-cpp-dev libspdlog-dev libfmt-dev catch2 libhdf5-dev libcli11-dev
  libosmesa6-dev libpng-dev  # offscreen MuJoCo rendering (envs/render), PNG pictures
  python3 python3-numpy python3-h5py python3-matplotlib python3-pot
  slurmctld slurmd slurm-client munge  # tests/cli/slurm_local.sh: a private one-node Slurm for sweep.sh --slurm
  python3-torch           # loads `otql export` policies (python/, tests/cli/export_python.sh)
  libgrpc++-dev protobuf-compiler protobuf-compiler-grpc  # otql serve (gRPC) and the TensorBoard writer: C++ made at build time
  python3-grpcio python3-protobuf  # the Python client (clients/python/), its stubs from grpc_python_plugin
  clang-14 libclang-rt-14-dev  # libFuzzer + ASan/UBSan for the serve request decoder (tests/fuzz/serve_decode.sh)
)

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PKGS[@]} packages present"
else
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# LibTorch must use OpenBLAS, not the reference BLAS: select it through alternatives. The
# OpenMP build shares LibTorch's (libgomp) thread pool; the pthread build would add a second
# pool of spinning threads (see otql/machine.h), so the OpenMP one is selected even where
# libopenblas0-pthread is installed too.
arch=$(dpkg --print-architecture 2>/dev/null || echo amd64)
triplet=$(gcc -dumpmachine 2>/dev/null || echo x86_64-linux-gnu)
for lib in libblas.so.3 liblapack.so.3 libopenblas.so.0; do
  alt="${lib}-${triplet}"
  cand=$(update-alternatives --list "$alt" 2>/dev/null | grep openblas-openmp | head -1 || true)
  if [ -n "$cand" ]; then
    cur=$(readlink -f "/etc/alternatives/$alt" 2>/dev/null || true)
    if [ "$cur" != "$(readlink -f "$cand")" ]; then
      SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
      $SUDO update-alternatives --set "$alt" "$cand" >/dev/null
      echo "setup: $alt -> $cand"
    fi
  fi
done
: "$arch"
