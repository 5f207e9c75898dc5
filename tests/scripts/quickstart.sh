#!/usr/bin/env bash
# scripts/quickstart.sh --no-build --quick --out DIR: uses the existing build, writes into DIR
# relative to the caller (not the repository's runs/), and says that --quick figures differ;
# --no-build without a build is refused (exit 2).
set -u
src=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
mkdir -p "$tmp/here"
cd "$tmp/here" || exit 1
out=$(bash "$src/scripts/quickstart.sh" --no-build --quick --out moons 2>&1); rc=$?
[ "$rc" = 0 ] || { echo "FAIL: quickstart --no-build --quick exited $rc:"; echo "$out" | tail -5; fail=1; }
for f in results.csv results.json moons_inside.png; do
  [ -s "$tmp/here/moons/$f" ] || { echo "FAIL: no moons/$f below the caller's directory"; fail=1; }
done
grep -qF "note: --quick trains a smaller study" <<<"$out" || { echo "FAIL: no note on the --quick figures"; fail=1; }
grep -qF "Configuring" <<<"$out" && { echo "FAIL: --no-build configured the build"; fail=1; }
# A repository without build/otql: --no-build stops with exit 2 and says what to do.
mkdir -p "$tmp/repo/scripts" && cp "$src/scripts/quickstart.sh" "$tmp/repo/scripts/"
out=$(bash "$tmp/repo/scripts/quickstart.sh" --no-build 2>&1); rc=$?
[ "$rc" = 2 ] && grep -qF "build/otql does not exist" <<<"$out" ||
  { echo "FAIL: --no-build without a build: rc=$rc, $out"; fail=1; }
[ "$fail" = 0 ] && echo "quickstart: ok"
exit $fail
