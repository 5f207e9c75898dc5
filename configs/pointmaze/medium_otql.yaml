# OTQL on pointmaze-medium-task1 (~8 min on one core at ~17 steps/s).
base: train_base.yaml
task: pointmaze-medium-task1
dataset:
  path: datasets/pointmaze-medium-navigate.h5
agent:
  name: otql
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  num_samples: 5          # N, best of N
  num_value_samples: 4    # K_v
  bc_steps: 0
  flow:
    hidden: [256, 256, 256]
    nfe: 2
    clip: true
  critic:
    num_critics: 2
    hidden: [256, 256, 256, 256]
    layer_norm: true
    tau: 0.005
    rho: 0.0
  coupling:
    kind: wcot
    lambda: 3.0
    w_max: 100.0
    alpha: 1.0
    eps: 0.05
runner:
  steps: 8000
