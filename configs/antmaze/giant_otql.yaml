# otql on antmaze-giant (any task: task=antmaze-giant-taskK), CPU-sized: train_base.yaml and the
# point maze's agents/otql.yaml (the paper's antmaze row for OTQL: lambda 2, w_max 3, N 1, NFE 2),
# gamma 0.995 as the paper and qam (reproduce.py:292) on giant mazes.
base: [train_base.yaml, ../pointmaze/agents/otql.yaml]
task: antmaze-giant-task1
dataset:
  path: ../../datasets/antmaze-giant-navigate.h5
runner:
  gamma: 0.995
