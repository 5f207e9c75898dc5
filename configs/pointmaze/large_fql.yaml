# FQL on pointmaze-large-task1: BC flow (NFE 10 distillation target) + one-step policy.
base: train_base.yaml
task: pointmaze-large-task1
dataset:
  path: datasets/pointmaze-large-navigate.h5
agent:
  name: fql
  alpha: 10.0
  normalize_q_loss: false
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  actor_hidden: [256, 256, 256]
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
  steps: 12000
