# qc on pointmaze-medium (any task: task=pointmaze-medium-taskK), CPU-sized: see train_base.yaml and agents/qc.yaml.
base: [train_base.yaml, agents/qc.yaml]
task: pointmaze-medium-task1
dataset:
  path: ../../datasets/pointmaze-medium-navigate.h5
