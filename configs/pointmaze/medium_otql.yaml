# otql on pointmaze-medium (any task: task=pointmaze-medium-taskK), CPU-sized: see train_base.yaml and agents/otql.yaml.
base: [train_base.yaml, agents/otql.yaml]
task: pointmaze-medium-task1
dataset:
  path: ../../datasets/pointmaze-medium-navigate.h5
