# fql on pointmaze-medium (any task: task=pointmaze-medium-taskK), CPU-sized: see train_base.yaml and agents/fql.yaml.
base: [train_base.yaml, agents/fql.yaml]
task: pointmaze-medium-task1
dataset:
  path: ../../datasets/pointmaze-medium-navigate.h5
