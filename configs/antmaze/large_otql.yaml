# otql on antmaze-large (any task: task=antmaze-large-taskK), CPU-sized: train_base.yaml and the
# point maze's agents/otql.yaml (the paper's antmaze row for OTQL: lambda 2, w_max 3, N 1, NFE 2).
base: [train_base.yaml, ../pointmaze/agents/otql.yaml]
task: antmaze-large-task1
dataset:
  path: ../../datasets/antmaze-large-navigate.h5
