#!/usr/bin/env bash
# The episode intake of `otql serve` under libFuzzer (tests/fuzz/fuzz_episode_store.cpp): bytes
# -> Episode -> decode_episode -> EpisodeStore::append -> read back, with clang-14 and
# ASan + UBSan, the store on tmpfs, for RUNS inputs or SECONDS, whichever comes first, from the
# corpus of tests/fuzz/seeds.py. A crash, a sanitizer report, an acknowledged episode that reads
# back different, or a refusal that leaves a file fails the test.
# Usage: episode_store.sh SOURCE_DIR BUILD_DIR [SECONDS=30] [RUNS=200000]
set -eu
src=$1
build=$2
seconds=${3:-30}
runs=${4:-200000}
cxx=$(command -v clang++-14 || true)
[ -n "$cxx" ] || { echo "FAIL: clang++-14 missing (scripts/setup.sh installs clang-14 and libclang-rt-14-dev)"; exit 1; }
tmp=$(mktemp -d)
store=$(mktemp -d -p /dev/shm 2>/dev/null || mktemp -d)
trap '[ -n "${KEEP_FUZZ:-}" ] && cp "$tmp"/crash-* "$KEEP_FUZZ"/ 2>/dev/null; rm -rf "$tmp" "$store"' EXIT
gen=$build/proto_gen
[ -f "$gen/otql_policy.pb.cc" ] || { echo "FAIL: $gen/otql_policy.pb.cc missing (build the project first)"; exit 1; }
flags=(-std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -I "$src" -I "$gen"
       $(pkg-config --cflags hdf5 2>/dev/null || echo -I/usr/include/hdf5/serial))
"$cxx" "${flags[@]}" "$src/tests/fuzz/fuzz_episode_store.cpp" "$src/otql/serve/decode.cpp" \
  "$src/otql/serve/episode_store.cpp" "$src/otql/data/dataset.cpp" "$src/otql/data/h5.cpp" "$src/otql/core/files.cpp" \
  "$gen/otql_policy.pb.cc" $(pkg-config --libs protobuf) \
  $(pkg-config --libs hdf5 2>/dev/null || echo -L/usr/lib/x86_64-linux-gnu/hdf5/serial -lhdf5) \
  -o "$tmp/fuzz" 2>"$tmp/build.log" || { tail -30 "$tmp/build.log"; echo "FAIL: build"; exit 1; }
mkdir -p "$tmp/corpus"
/usr/bin/python3 "$src/tests/fuzz/seeds.py" "$build/clients/python" "$tmp/corpus"
# HDF5's own allocations are not instrumented and live until exit: leaks are not checked here.
FUZZ_STORE_DIR=$store ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 "$tmp/fuzz" -max_total_time="$seconds" -runs="$runs" \
  -rss_limit_mb=1536 -malloc_limit_mb=512 -max_len=8192 -print_final_stats=1 -artifact_prefix="$tmp/" "$tmp/corpus" \
  >"$tmp/fuzz.log" 2>&1 && rc=0 || rc=$?  # (set -e must not end the script here)
grep -E "stat::number_of_executed_units|stat::peak_rss_mb|episodes stored|store refused" "$tmp/fuzz.log" | tail -6
if [ $rc -ne 0 ]; then
  tail -40 "$tmp/fuzz.log"
  for f in "$tmp"/crash-* "$tmp"/oom-* "$tmp"/timeout-*; do [ -f "$f" ] && { echo "input:"; xxd "$f" | head -20; }; done
  echo "FAIL: the fuzzer found an input that breaks the episode intake (exit $rc)"
  exit 1
fi
stored=$(find "$store" -name 'ep_*.h5' | wc -l)
echo "ok: $(grep -o 'stat::number_of_executed_units: [0-9]*' "$tmp/fuzz.log" | awk '{print $2}') inputs, no crash; $stored files left (removed as they go)"
