#!/usr/bin/python3
"""Seed corpus for tests/fuzz/serve_decode.sh: valid ActRequest and Episode encodings (with and
without images, an instruction, a success cut) written as files, from the Python stubs that
CMake generated. Usage: seeds.py STUBS_DIR OUT_DIR"""
import os
import sys

sys.path.insert(0, sys.argv[1])
import otql_policy_pb2 as pb  # noqa: E402

out = sys.argv[2]
img = dict(camera="front", height=2, width=2, channels=3, dtype="uint8", data=bytes(range(12)))
seeds = [
    pb.ActRequest(state=[0.1, 0.2, 0.3, 0.4]),
    pb.ActRequest(state=[0.1, 0.2, 0.3, 0.4], images=[pb.Image(**img)], instruction="open the door", seed=3),
    pb.ActRequest(state=[float("nan")] * 4, request_id=7),
]
steps = [pb.Step(state=[t, 1, 2, 3], action=[0.5, -0.5], success=t == 2, reward=-1.0, images=[pb.Image(**img)])
         for t in range(4)]
seeds += [
    pb.Episode(steps=steps, final_state=[4, 1, 2, 3], final_images=[pb.Image(**img)], has_rewards=True),
    pb.Episode(steps=[pb.Step(state=[0, 0, 0, 0], action=[0, 0])], final_state=[1, 1, 1, 1], demo=True,
               instruction="x", policy_version=2, client="robot"),
]
for k, m in enumerate(seeds):
    with open(os.path.join(out, f"seed{k}"), "wb") as f:
        f.write(m.SerializeToString())
