#!/usr/bin/python3
"""Checks policies written by `otql export` from Python, without otql.

For each FILE: torch.jit.load() it, read its metadata, call forward() on the embedded
example observations and noise and compare with the actions the C++ agent produced for them
(example_actions), call act(example_obs, example_seed) and compare with example_seed_actions
(the C++ agent's act() after torch::manual_seed of that seed), then act() on new observations
for shape, finiteness, the clip range and repeatability; one observation given 1-D (and as float64,
numpy's default) must give the first row's chunk; one malformed input must be refused with a
message that names the expected shape. Exit 0 when every file passes, 1 otherwise (one line per failure).
Usage: python/otql_policy_check.py [--tol 1e-5] [--perturb X] FILE...
--perturb X adds X to the recorded actions first: the check must then fail (a test of the test).
"""
import argparse
import sys

import torch

parser = argparse.ArgumentParser()
parser.add_argument("files", nargs="+")
parser.add_argument("--tol", type=float, default=1e-5)
parser.add_argument("--perturb", type=float, default=0.0)
args = parser.parse_args()

failures = 0


def fail(path, what):
    global failures
    failures += 1
    print(f"FAIL: {path}: {what}")


for path in args.files:
    failures_before = failures
    policy = torch.jit.load(path)
    meta = {k: getattr(policy, k) for k in ("format_version", "agent", "task", "kind", "obs_dim", "act_dim",
                                              "horizon", "nfe", "num_samples", "noise_dim")}
    if meta["format_version"] != 1:
        fail(path, f"format_version {meta['format_version']}, this check knows 1")
        continue
    H, da, N, D = meta["horizon"], meta["act_dim"], meta["num_samples"], meta["noise_dim"]
    obs, noise = policy.example_obs, policy.example_noise
    B = obs.shape[0]
    if D != H * da or tuple(noise.shape) != (B, N, D) or tuple(obs.shape) != (B, meta["obs_dim"]):
        fail(path, f"example shapes obs {tuple(obs.shape)}, noise {tuple(noise.shape)} do not fit {meta}")
        continue
    with torch.no_grad():
        got = policy(obs, noise)
        want = policy.example_actions + args.perturb
        diff = (got - want).abs().max().item()
        if tuple(got.shape) != (B, H, da) or not diff <= args.tol:
            fail(path, f"forward: shape {tuple(got.shape)}, max |diff| to the C++ actions {diff:.3g} (tol {args.tol:g})")
        got_seed = policy.act(obs, policy.example_seed)
        seed_diff = (got_seed - policy.example_seed_actions - args.perturb).abs().max().item()
        if not seed_diff <= args.tol:
            fail(path, f"act(obs, seed): max |diff| to the C++ act() {seed_diff:.3g} (tol {args.tol:g})")

        # New observations, batch sizes 1 and 7: shape, finite, in the clip range, repeatable.
        g = torch.Generator().manual_seed(123)
        for rows in (1, 7):
            o = obs[:1] + torch.randn(rows, meta["obs_dim"], generator=g) * obs.std(0, keepdim=True).clamp(min=1e-3)
            a = policy.act(o, 42)
            bound = policy.clip_value if policy.kind == "flow" and policy.clip else 1.0
            unbounded = policy.kind == "flow" and not policy.clip
            if tuple(a.shape) != (rows, H, da) or not torch.isfinite(a).all():
                fail(path, f"act on {rows} new observations: shape {tuple(a.shape)}, finite {bool(torch.isfinite(a).all())}")
            elif not unbounded and a.abs().max().item() > bound:
                fail(path, f"act: |action| {a.abs().max().item():.3g} beyond the clip {bound:g}")
            elif not torch.equal(a, policy.act(o, 42)):
                fail(path, "act(obs, 42) twice gave different actions")
        # One observation, 1-D, and numpy's float64: the first example's chunk, [H, da].
        one = policy(obs[0], noise[0])
        if tuple(one.shape) != (H, da) or not (one - got[0]).abs().max().item() <= 1e-6:
            fail(path, f"forward(obs[0], noise[0]): shape {tuple(one.shape)}, not the first row's chunk")
        one64 = policy(obs[0].double(), noise[0].double())
        if one64.dtype != torch.float32 or not (one64 - got[0]).abs().max().item() <= 1e-6:
            fail(path, f"forward on float64 inputs: dtype {one64.dtype}, not the float32 row's chunk")
        if tuple(policy.act(obs[0].double(), 42).shape) != (H, da):
            fail(path, "act on one float64 observation: not one chunk")
        try:
            policy(obs[:, :-1] if meta["obs_dim"] > 1 else obs.repeat(1, 2), noise)
            fail(path, "an observation of the wrong width was accepted")
        except (RuntimeError, torch.jit.Error) as e:
            if f"[{meta['obs_dim']}] expected" not in str(e):
                fail(path, f"the wrong width's error does not name the expected shape: {str(e)[-200:]}")
    status = "ok" if failures == failures_before else "FAILED"
    print(f"{status}: {path}: {meta['agent']} ({meta['kind']}, task {meta['task']}, H {H}, act_dim {da}, N {N}, NFE {meta['nfe']}): "
          f"forward max |diff| {diff:.2g}, act(seed) {seed_diff:.2g} on {B} examples")

sys.exit(1 if failures else 0)
