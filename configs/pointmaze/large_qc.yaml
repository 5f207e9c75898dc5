# qc on pointmaze-large (any task: task=pointmaze-large-taskK), CPU-sized: see train_base.yaml and agents/qc.yaml.
base: [train_base.yaml, agents/qc.yaml]
task: pointmaze-large-task1
dataset:
  path: ../../datasets/pointmaze-large-navigate.h5
