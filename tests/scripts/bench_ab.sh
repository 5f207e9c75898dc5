#!/usr/bin/env bash
# scripts/bench_ab.sh (alternating A/B timing of builds) against stand-in binaries that write a
# bench JSON: argument errors (exit 2), the dry run's commands, the alternation, the medians,
# and a failing build (exit 1). Nothing is benchmarked.
#   bash tests/scripts/bench_ab.sh SOURCE_DIR
set -uo pipefail
src=$(cd "$1" && pwd)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/repo/scripts" && cp "$src/scripts/bench_ab.sh" "$tmp/repo/scripts/"
me=$tmp/repo/scripts/bench_ab.sh
fail=0
. "$src/tests/cli/expect.sh"

# A stand-in `otql`: its ms/step comes from a list, one per call (a counter file per binary).
fake() {  # path list...
  local f=$1; shift
  cat > "$f" <<EOS
#!/usr/bin/env bash
n=\$(cat "$f.count" 2>/dev/null || echo 0); echo \$((n + 1)) > "$f.count"
ms=(${*}); json=""
while [ \$# -gt 0 ]; do [ "\$1" = --json ] && json=\$2; shift; done
echo "\$(date +%s%N) \$n" >> "$tmp/order"
printf '{"rows": [{"ms_per_step": %s, "fraction_of_best_gemm": 0.5}]}' "\${ms[\$n]}" > "\$json"
EOS
  chmod +x "$f"
}
fake "$tmp/a" 10 30 20
fake "$tmp/b" 15 15 15
printf '#!/usr/bin/env bash\necho boom; exit 1\n' > "$tmp/bad"; chmod +x "$tmp/bad"

expect 0 "Alternating A/B timing" -- "$me" --help
expect 2 "--reps must be a positive integer" -- "$me" --reps 0 a="$tmp/a"
expect 2 "name at least one LABEL=BINARY" -- "$me"
expect 2 "is not an executable file" -- "$me" a="$tmp/missing"
expect 2 "given twice" -- "$me" a="$tmp/a" a="$tmp/b"
expect 2 "is not LABEL=BINARY" -- "$me" "$tmp/a"
expect 2 "unknown option" -- "$me" --fast a="$tmp/a"
expect 0 "thread_counts=[2] agent.flow.nfe=3 --out" -- "$me" --dry-run --threads 2 a="$tmp/a" -- agent.flow.nfe=3
[ ! -e "$tmp/a.count" ] || { echo "FAIL: the dry run ran the binary"; fail=1; }

out=$("$me" --reps 3 --json-dir "$tmp/j" a="$tmp/a" b="$tmp/b" 2>&1); rc=$?
[ $rc = 0 ] || { echo "FAIL: A/B run exit $rc"; echo "$out"; fail=1; }
grep -qF "a: median 20.000 ms/step over 3 rounds" <<<"$out" || { echo "FAIL: median of 10, 30, 20"; echo "$out"; fail=1; }
grep -qF "b: median 15.000 ms/step" <<<"$out" || { echo "FAIL: median of b"; echo "$out"; fail=1; }
# Alternation: a, b, a, b, a, b (the per-binary counters in call order).
[ "$(awk '{ print $2 }' "$tmp/order" | tr -d '\n')" = 001122 ] || { echo "FAIL: runs did not alternate"; cat "$tmp/order"; fail=1; }
[ -f "$tmp/j/a-3.json" ] && [ -f "$tmp/j/b-1.json" ] || { echo "FAIL: JSON not kept in --json-dir"; fail=1; }

out=$("$me" --reps 1 a="$tmp/bad" 2>&1); rc=$?
[ $rc = 1 ] && grep -qF "a round 1: failed" <<<"$out" || { echo "FAIL: a failing build: exit $rc"; echo "$out"; fail=1; }

[ $fail = 0 ] && echo "bench_ab: ok"
exit $fail
