# otql on humanoidmaze-large (any task: task=humanoidmaze-large-taskK), CPU-sized: train_base.yaml and the
# point maze's agents/otql.yaml; OTQL at the paper's humanoidmaze row (lambda 5, w_max 1, N 1, NFE 2).
base: [train_base.yaml, ../pointmaze/agents/otql.yaml]
task: humanoidmaze-large-task1
dataset:
  path: ../../datasets/humanoidmaze-large-navigate.h5
agent:
  critic: {rho: 0.0}   # the paper / qam reproduce.py:297: rho 0 on humanoidmaze
  coupling: {lambda: 5.0, w_max: 1.0}
