#!/usr/bin/env bash
# The request decoder of `otql serve` under libFuzzer (issue 17 §4, beside the Catch2 pass of
# random and truncated encodings in tests/serve/test_serve.cpp): builds tests/fuzz/
# fuzz_serve_decode.cpp with clang-14 (-fsanitize=fuzzer,address,undefined) against the protobuf
# stubs CMake generated, seeds a corpus with valid messages (tests/fuzz/seeds.py), then runs
# the fuzzer for RUNS inputs or SECONDS, whichever comes first. Any crash, sanitizer report,
# leak or out-of-memory fails the test (libFuzzer exits non-zero and writes the input).
# Usage: serve_decode.sh SOURCE_DIR BUILD_DIR [SECONDS=30] [RUNS=2000000]
set -eu
src=$1
build=$2
seconds=${3:-30}
runs=${4:-2000000}
cxx=$(command -v clang++-14 || true)
[ -n "$cxx" ] || { echo "FAIL: clang++-14 missing (scripts/setup.sh installs clang-14 and libclang-rt-14-dev)"; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
gen=$build/proto_gen
[ -f "$gen/otql_policy.pb.cc" ] || { echo "FAIL: $gen/otql_policy.pb.cc missing (build the project first)"; exit 1; }
flags=(-std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -I "$src" -I "$gen")
"$cxx" "${flags[@]}" "$src/tests/fuzz/fuzz_serve_decode.cpp" "$src/otql/serve/decode.cpp" "$gen/otql_policy.pb.cc" \
  $(pkg-config --libs protobuf) -o "$tmp/fuzz" 2>"$tmp/build.log" || { cat "$tmp/build.log"; echo "FAIL: build"; exit 1; }
mkdir -p "$tmp/corpus"
/usr/bin/python3 "$src/tests/fuzz/seeds.py" "$build/clients/python" "$tmp/corpus"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 "$tmp/fuzz" -max_total_time="$seconds" -runs="$runs" -rss_limit_mb=1024 \
  -malloc_limit_mb=256 -max_len=4096 -print_final_stats=1 -artifact_prefix="$tmp/" "$tmp/corpus" >"$tmp/fuzz.log" 2>&1 && rc=0 || rc=$?  # (set -e must not end the script here)
grep -E "^#[0-9]+.*DONE|stat::number_of_executed_units|stat::peak_rss_mb" "$tmp/fuzz.log" | tail -3
if [ $rc -ne 0 ]; then
  tail -40 "$tmp/fuzz.log"
  for f in "$tmp"/crash-* "$tmp"/leak-* "$tmp"/oom-* "$tmp"/timeout-*; do [ -f "$f" ] && { echo "input:"; xxd "$f" | head -20; }; done
  echo "FAIL: the fuzzer found an input that breaks the decoder (exit $rc)"
  exit 1
fi
echo "ok: $(grep -o 'stat::number_of_executed_units: [0-9]*' "$tmp/fuzz.log" | awk '{print $2}') inputs, no crash"
