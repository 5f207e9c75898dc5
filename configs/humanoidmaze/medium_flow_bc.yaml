# flow_bc on humanoidmaze-medium (any task: task=humanoidmaze-medium-taskK), CPU-sized: train_base.yaml and the
# point maze's agents/flow_bc.yaml; OTQL at the paper's humanoidmaze row (lambda 5, w_max 1, N 1, NFE 2).
base: [train_base.yaml, ../pointmaze/agents/flow_bc.yaml]
task: humanoidmaze-medium-task1
dataset:
  path: ../../datasets/humanoidmaze-medium-navigate.h5
