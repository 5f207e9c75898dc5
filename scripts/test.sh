#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds otql (Release) and runs every test through ctest.
#   scripts/test.sh [--sanitize]
# --sanitize then also builds the Catch2 suite with ASan + UBSan (build-asan/, -DOTQL_SANITIZE=ON)
# and runs it without the [slow] cases. Leak checking is off: LibTorch, OpenMP and Mesa keep
# allocations alive until exit, which LeakSanitizer would report as ours.
set -euo pipefail
cd "$(dirname "$0")/.."
sanitize=0
for arg in "$@"; do
  case $arg in
    --sanitize) sanitize=1 ;;
    *) echo "usage: scripts/test.sh [--sanitize]" >&2; exit 2 ;;
  esac
done
scripts/setup.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
(cd build && ctest -j"$(nproc)" --output-on-failure --timeout 600)
if [ "$sanitize" = 1 ]; then
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Release -DOTQL_SANITIZE=ON
  cmake --build build-asan -j"$(nproc)" --target otql_tests
  ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    build-asan/tests/otql_tests "~[slow]"
fi
