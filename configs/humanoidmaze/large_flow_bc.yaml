# flow_bc on humanoidmaze-large (any task: task=humanoidmaze-large-taskK), CPU-sized: train_base.yaml and the
# point maze's agents/flow_bc.yaml; OTQL at the paper's humanoidmaze row (lambda 5, w_max 1, N 1, NFE 2).
base: [train_base.yaml, ../pointmaze/agents/flow_bc.yaml]
task: humanoidmaze-large-task1
dataset:
  path: ../../datasets/humanoidmaze-large-navigate.h5
