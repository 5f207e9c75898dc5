#!/usr/bin/python3
"""The Python client (clients/python/otql_client) against a running `otql serve` of POLICY:
spec() matches the module's attributes; act(state, seed) equals the TorchScript module's own
act(obs, seed) (the file `otql export` wrote, loaded here with torch) within 1e-5; stream()
answers in order with the same chunks and reports a bad request in-stream; send_episode() is
acknowledged; a wrong token is UNAUTHENTICATED and a wrong width INVALID_ARGUMENT naming 'state'.
Usage: python_client_check.py ADDR TOKEN POLICY.pt
Prints 'N passed, M failed'; exit 1 on any failure."""
import sys

import numpy as np
import torch

sys.path.insert(0, __file__.rsplit("/tests/", 1)[0] + "/clients/python")
from otql_client import OtqlClient, OtqlError  # noqa: E402

addr, token, policy_file = sys.argv[1:4]
passed = failed = 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
        print(f"ok: {what}")
    else:
        failed += 1
        print(f"FAIL: {what}")


m = torch.jit.load(policy_file)
c = OtqlClient(addr, token=token)
s = c.spec()
check(s["state_dim"] == m.obs_dim and s["action_dim"] == m.act_dim and s["horizon"] == m.horizon,
      f"spec widths {s['state_dim']} {s['action_dim']} {s['horizon']}")
check(s["task"] == m.task and s["agent"] == m.agent, f"spec task/agent {s['task']} {s['agent']}")

obs = m.example_obs.numpy()
for i, seed in enumerate([0, 3, 99]):
    want = m.act(torch.from_numpy(obs[i:i + 1]), seed)[0].numpy()
    info = {}
    got = c.act(obs[i], seed=seed, info=info)
    check(got.shape == want.shape and float(np.abs(got - want).max()) <= 1e-5,
          f"act(seed={seed}) == module.act: max diff {float(np.abs(got - want).max()):.2e}, batch {info.get('batch_size')}")

try:
    c.act(obs[0][:-1])
    check(False, "short state refused")
except OtqlError as e:
    check(e.code.name == "INVALID_ARGUMENT" and str(e).startswith("INVALID_ARGUMENT: state:"), f"short state: {e}")
try:
    c.act(obs[0], instruction="pick up the cube")
    check(False, "instruction refused")
except OtqlError as e:
    check(e.code.name == "INVALID_ARGUMENT" and "instruction:" in str(e), f"instruction: {e}")
try:
    OtqlClient(addr, token="wrong").spec()
    check(False, "wrong token refused")
except OtqlError as e:
    check(e.code.name == "UNAUTHENTICATED", f"wrong token: {e}")

states = [obs[i % len(obs)] for i in range(12)]
states[5] = obs[0][:1]
out = list(c.stream(states, seeds=list(range(12))))
check([o[0] for o in out] == list(range(12)), "stream: one answer per request, in order")
check(isinstance(out[5][1], OtqlError) and str(out[5][1]).startswith("state:"), f"stream: bad request in-stream ({out[5][1]})")
ok = all(np.abs(out[i][1] - m.act(torch.from_numpy(states[i][None]), i)[0].numpy()).max() <= 1e-5
         for i in range(12) if i != 5)
check(ok, "stream chunks == module.act")

T = 6
ack = c.send_episode(np.tile(obs[0], (T, 1)), np.zeros((T, s["action_dim"])), obs[1],
                     successes=[False] * (T - 1) + [True], policy_version=s["policy_version"])
check(ack["stored_episodes"] >= 1, f"send_episode acknowledged: {ack}")
print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
