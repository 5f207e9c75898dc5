#!/usr/bin/env bash
# Issue 16 end to end with the real binary, tiny: 16x16 frames, a few steps and episodes per
# stage of scripts/vla_protocol.sh (data -> pretrain -> SFT -> rounds -> OTQL -> tables), then the
# backbone's errors through the CLI (exit 2, naming vla.backbone and the file).
set -u
otql=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() {
  local what=$1
  shift
  if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; fail=1; fi
}
cd "$src" || exit 1
if ! bash scripts/vla_protocol.sh --otql "$otql" --root "$tmp/vla" --tiny all >"$tmp/run.log" 2>&1; then
  tail -40 "$tmp/run.log"
  echo "FAIL: the tiny protocol did not finish"
  exit 1
fi
check "pretrain wrote the backbone" test -s "$tmp/vla/backbone.pt"
check "pretrain logged its loss" grep -q cfm_loss "$tmp/vla/pretrain/metrics.csv"
check "SFT evaluated" grep -q '"success_rate"' "$tmp/vla/sft-seed0/summary.json"
check "the rounds wrote their rollouts as a dataset" test -s "$tmp/vla/vla-open-microwave-rollouts30-seed0.h5"
check "the rounds collected 2 episodes" grep -q '"episodes": 2' "$tmp/vla/rounds-seed0/summary.json"
check "OTQL trained on demos + rollouts" grep -q "appended" "$tmp/vla/otql-seed0/log.txt"
check "OTQL evaluated at NFE 3" grep -qE '"nfe_per_action": 0\.(3|29)' "$tmp/vla/otql-seed0/summary.json"
check "the results table has the seed's row" grep -qE '^\| 0 \| [0-9.]+ \|' "$tmp/vla/results.md"
check "... and the CSV" test "$(wc -l <"$tmp/vla/results.csv")" = 2

demos=$tmp/vla/data/vla-open-microwave-demos10.h5
sft="--config configs/vla/sft.yaml obs_mode=pixels image_size=16 dataset.path=$demos runner.steps=1"
# shellcheck disable=SC2086
out=$("$otql" train $sft vla.backbone="$tmp/none.pt" --out "$tmp/e1" 2>&1)
rc=$?
check "a missing backbone file is bad input (exit 2)" test "$rc" = 2
check "... naming the key and the file" grep -qF "vla.backbone" <<<"$out"
check "... and the file" grep -qF "$tmp/none.pt" <<<"$out"
# shellcheck disable=SC2086
out=$("$otql" train $sft vla.backbone="$tmp/vla/backbone.pt" image_size=32 --out "$tmp/e2" 2>&1)
rc=$?
check "an image size the backbone does not read is bad input (exit 2)" test "$rc" = 2
check "... naming vla.backbone, the file and both sizes" \
  grep -qF "vla.backbone: $tmp/vla/backbone.pt: reads images of 16x16; the run's image_size is 32" <<<"$out"
echo "not a backbone" >"$tmp/bad.pt"
# shellcheck disable=SC2086
out=$("$otql" train $sft vla.backbone="$tmp/bad.pt" --out "$tmp/e3" 2>&1)
rc=$?
check "a file that is no backbone is bad input (exit 2)" test "$rc" = 2
check "... saying so" grep -qF "neither a backbone" <<<"$out"
# shellcheck disable=SC2086
out=$("$otql" train $sft vla.backbone="$tmp/vla/backbone.pt" obs_mode=state --out "$tmp/e4" 2>&1)
check "a VLA run without pixels is bad input (exit 2)" test $? = 2
exit $fail
