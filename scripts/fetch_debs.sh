#!/usr/bin/env bash
# Downloads (does not install) the Debian bookworm packages that scripts/device_check.sh
# unpacks on a GPU machine without network: every build dependency except LibTorch, which
# comes from the PyTorch installation there. Run here, where Debian's archive is reachable:
#   scripts/fetch_debs.sh [DIR]        (default: debs/)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-debs}
mkdir -p "$dir"
pkgs=(libmujoco-dev libmujoco2.2.2 libqhull-dev libqhull-r8.0 libqhullcpp8.0 libqhull8.0 libyaml-cpp-dev libyaml-cpp0.7
      libspdlog-dev libspdlog1.10 libfmt-dev libfmt9 catch2 libcli11-dev libhdf5-dev libhdf5-103-1 libhdf5-hl-100
      libsz2 libaec0 libcurl4 libtinyxml2-9 liblodepng0 libccd2 libccd-dev)
cd "$dir"
for p in "${pkgs[@]}"; do
  apt-get download "$p" >/dev/null 2>&1 || echo "fetch_debs.sh: $p not downloadable here (skipped)" >&2
done
ls -1 *.deb | wc -l | xargs echo "fetch_debs.sh: .deb files in $dir:"
