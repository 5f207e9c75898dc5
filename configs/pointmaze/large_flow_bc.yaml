# flow_bc on pointmaze-large-task1 (~2 min on one core).
base: train_base.yaml
task: pointmaze-large-task1
dataset:
  path: datasets/pointmaze-large-navigate.h5
agent:
  name: flow_bc
  lr: 3.0e-4
  flow:
    hidden: [256, 256, 256]
    nfe: 10
    clip: true
  coupling:
    kind: independent
runner:
  steps: 20000
