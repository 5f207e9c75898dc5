#!/usr/bin/python3
"""The Python client against a served VLA policy (cameras + instruction): spec() lists the
cameras, act() takes frames and an instruction (the same seed gives the same chunk, another
instruction another chunk), a request without frames is INVALID_ARGUMENT naming 'images', and
send_episode() with frames is stored. Usage: python_vla_check.py ADDR. Exit 1 on any failure."""
import sys

import numpy as np

sys.path.insert(0, __file__.rsplit("/tests/", 1)[0] + "/clients/python")
from otql_client import OtqlClient, OtqlError  # noqa: E402

failed = 0


def check(cond, what):
    global failed
    print(("ok: " if cond else "FAIL: ") + what)
    failed += not cond


c = OtqlClient(sys.argv[1])
s = c.spec()
cams = s["cameras"]
check(len(cams) == 1 and cams[0]["name"] == "front" and s["takes_instruction"], f"spec cameras {cams}")
check(s["control_hz"] > 0, f"spec control_hz {s['control_hz']}")
rng = np.random.default_rng(0)
state = rng.normal(size=s["state_dim"]).astype(np.float32)
frame = rng.integers(0, 256, size=(cams[0]["height"], cams[0]["width"], 3), dtype=np.uint8)
a = c.act(state, images=[frame], instruction="open the microwave door", seed=4)
b = c.act(state, images=[frame], instruction="open the microwave door", seed=4)
o = c.act(state, images=[frame], instruction="stack the cubes", seed=4)
check(a.shape == (s["horizon"], s["action_dim"]), f"act with frames and an instruction: {a.shape}")
check(np.array_equal(a, b), "the same seed gives the same chunk")
check(float(np.abs(a - o).max()) > 1e-5, "another instruction gives another chunk")
try:
    c.act(state)
    check(False, "a request without frames is refused")
except OtqlError as e:
    check(str(e).startswith("INVALID_ARGUMENT: images:"), f"a request without frames: {e}")
T = 3
ack = c.send_episode(np.tile(state, (T, 1)), np.zeros((T, s["action_dim"])), state, successes=[0, 0, 1],
                     images=[[frame]] * T, final_images=[frame])
check(ack["stored_episodes"] >= 1, f"send_episode with frames: {ack}")
sys.exit(1 if failed else 0)
