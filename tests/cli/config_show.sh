#!/usr/bin/env bash
# `otql config show`: every key with its resolved value, type, default, rule and description;
# overrides and agent.name change the listing; bad input is the same error, exit 2, as the
# subcommand's own; --format yaml loads back as a config; each work subcommand's --help points here.
set -u -o pipefail  # squeezed's status is the binary's, not tr's
otql=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
printf 'runner:\n  batch: 64\n' >"$tmp/small.yaml"
. "$(dirname "$0")/expect.sh"  # expect CODE PATTERN -- command...
# A known key: value, type, default, rule, description (spaces squeezed: the comments are aligned).
# Each run of the binary costs seconds (it loads LibTorch), so one listing serves several checks.
squeezed() { "$@" 2>&1 | tr -s ' '; }
has() {  # has FILE PATTERN: a listing kept in FILE holds PATTERN
  if grep -qF -- "$2" "$1"; then echo "ok: $(basename "$1") has '$2'"; else echo "FAIL: $(basename "$1") lacks '$2'"; fail=1; fi
}
squeezed "$otql" config show >"$tmp/train.txt" || { echo "FAIL: config show exits $?"; fail=1; }
has "$tmp/train.txt" "runner.steps = 20000 # integer, default 20000, >= 0: gradient steps on the dataset"
has "$tmp/train.txt" "runner.mode = offline # string, default offline, one of offline|online|offline_to_online|rounds"
has "$tmp/train.txt" "agent.coupling.kind = wcot"
# An override and a file give the resolved value; the default stays.
squeezed "$otql" config show runner.steps=7 --config "$tmp/small.yaml" >"$tmp/resolved.txt"
has "$tmp/resolved.txt" "runner.steps = 7 # integer, default 20000"
has "$tmp/resolved.txt" "runner.batch = 64 # integer, default 256"
# agent.name picks the agent's keys, with that agent's defaults.
squeezed "$otql" config show agent.name=fql >"$tmp/fql.txt"
has "$tmp/fql.txt" "agent.alpha = 10 # number, default 10, >= 0: fql: distillation weight"
has "$tmp/fql.txt" "agent.flow.nfe = 10 # integer, default 10"
if grep -q '^agent.coupling' "$tmp/fql.txt"; then echo "FAIL: otql's keys listed for fql"; fail=1; fi
# Every subcommand's config.
expect 0 "train.steps = 5000" -- squeezed "$otql" config show --for toy-moons
expect 0 "episodes = 1000 # integer, default 1000, >= 1: episodes to collect" -- squeezed "$otql" config show --for collect
expect 0 "sizes = [64, 256, 1024] # list of integers, default [64, 256, 1024], each >= 2" -- \
  squeezed "$otql" config show --for bench-sinkhorn
expect 0 "agent.name = qc" -- squeezed "$otql" config show --for bench-update agent.name=qc
expect 0 "nfes = [1, 2, 3, 5, 10]" -- squeezed "$otql" config show --for bench-act
expect 0 "num_envs = 50" -- squeezed "$otql" config show --for bench-env
# Bad input: exit 2 and the very message `otql train` gives.
expect 2 "runner.stpes: unknown key" -- "$otql" config show runner.stpes=1
expect 2 "agent.name: 'td3' is not one of" -- "$otql" config show agent.name=td3
expect 2 "File does not exist" -- "$otql" config show --config "$tmp/missing.yaml"
expect 2 "--for" -- "$otql" config show --for nowhere
printf 'runner:\n  steps: lots\n' >"$tmp/type.yaml"
train_err=$("$otql" train --config "$tmp/type.yaml" --out "$tmp/r1" 2>&1 >/dev/null)
show_err=$("$otql" config show --config "$tmp/type.yaml" 2>&1 >/dev/null)
if [ "$train_err" != "$show_err" ] || [ -z "$show_err" ]; then
  echo "FAIL: config show and train differ on a bad config: '$show_err' vs '$train_err'"; fail=1
else
  echo "ok: same error as train: $show_err"
fi
# --format yaml is a config file: read back, it lists the same values.
args=(agent.name=dsrl runner.steps=3)
"$otql" config show --format yaml "${args[@]}" >"$tmp/all.yaml" || { echo "FAIL: --format yaml exits $?"; fail=1; }
"$otql" config show "${args[@]}" | tail -n +2 >"$tmp/want.txt"
"$otql" config show --config "$tmp/all.yaml" | tail -n +2 >"$tmp/got.txt"
if ! cmp -s "$tmp/want.txt" "$tmp/got.txt"; then
  echo "FAIL: --format yaml does not read back the same:"; diff "$tmp/want.txt" "$tmp/got.txt" | head; fail=1
else
  echo "ok: --format yaml reads back"
fi
# Each work subcommand's --help points to its listing.
for cmd in "train:train" "collect:collect" "bench update:bench-update" "bench act:bench-act" \
           "bench env:bench-env" "bench sinkhorn:bench-sinkhorn" "toy moons:toy-moons"; do
  # shellcheck disable=SC2086
  expect 0 "all config keys: otql config show --for ${cmd#*:}" -- "$otql" ${cmd%%:*} --help
done
exit $fail
