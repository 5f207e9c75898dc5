# QC on pointmaze-large-task1: BC flow, best of N = 32 chunks at NFE 10 for the target and
# at inference. Each update samples 32x10 flow evaluations per state, so fewer steps fit in
# the 10-minute budget than for the other agents (the cost the OTQL paper points at).
base: train_base.yaml
task: pointmaze-large-task1
dataset:
  path: datasets/pointmaze-large-navigate.h5
agent:
  name: qc
  num_samples: 32
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  flow:
    hidden: [256, 256, 256]
    nfe: 10
    clip: true
  critic:
    num_critics: 2
    hidden: [256, 256, 256, 256]
    layer_norm: true
    tau: 0.005
    rho: 0.0
runner:
  steps: 1000
  eval_every: 250
  checkpoint_every: 250
  log_every: 50
