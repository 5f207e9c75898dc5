# EWFM on pointmaze-medium-task1: OTQL's critic and advantage, e^(lambda A) weights on an
# independent-coupling CFM loss, NFE 10 at inference.
base: train_base.yaml
task: pointmaze-medium-task1
dataset:
  path: datasets/pointmaze-medium-navigate.h5
agent:
  name: ewfm
  lambda: 3.0
  w_max: 100.0
  num_samples: 1
  num_value_samples: 4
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
  steps: 6000
