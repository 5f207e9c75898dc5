#!/usr/bin/python3
"""Writes TorchScript files that look like otql policies (the attributes `otql export` sets) but
misbehave, for tests/serve/serve_attacks.sh: each is one way a policy file can be broken.
  nan.pt      always NaN                     short.pt  one value short per chunk (a heap over-read once)
  int.pt      int64 actions                  huge.pt   actions of 1e6 (must be clipped to [-1, 1])
  nan_on.pt   NaN only for obs[:, 0] > 100   raise_on.pt  raises only for obs[:, 0] > 100
Usage: broken_policies.py OUT_DIR OBS_DIM ACT_DIM HORIZON TASK
"""
import os
import sys

import torch

out, obs_dim, act_dim, horizon, task = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]


class Base(torch.nn.Module):
    def __init__(self, mode: int):
        super().__init__()
        self.format_version = 1
        self.obs_dim, self.act_dim, self.horizon = obs_dim, act_dim, horizon
        self.num_samples, self.noise_dim = 1, horizon * act_dim
        self.task, self.agent, self.kind = task, "broken", "flow"
        self.mode = mode

    def forward(self, obs: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
        B = obs.size(0)
        x = torch.zeros([B, self.horizon, self.act_dim])
        if self.mode == 0:
            return x + float("nan")
        if self.mode == 1:
            return torch.zeros([B, self.horizon * self.act_dim - 1])
        if self.mode == 2:
            return torch.zeros([B, self.horizon, self.act_dim], dtype=torch.int64)
        if self.mode == 3:
            return x + 1e6
        if self.mode == 4:
            return torch.where(obs[:, :1].unsqueeze(2) > 100.0, x + float("nan"), x)
        if bool((obs[:, 0] > 100.0).any()):
            raise RuntimeError("this policy breaks on large states")
        return x


os.makedirs(out, exist_ok=True)
for mode, name in enumerate(["nan", "short", "int", "huge", "nan_on", "raise_on"]):
    torch.jit.script(Base(mode)).save(os.path.join(out, name + ".pt"))
print("wrote 6 broken policies to", out)
