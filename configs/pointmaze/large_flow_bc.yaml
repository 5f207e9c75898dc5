# flow_bc on pointmaze-large (any task: task=pointmaze-large-taskK), CPU-sized: see train_base.yaml and agents/flow_bc.yaml.
base: [train_base.yaml, agents/flow_bc.yaml]
task: pointmaze-large-task1
dataset:
  path: ../../datasets/pointmaze-large-navigate.h5
