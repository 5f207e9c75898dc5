base: [train_base.yaml, agents/qam.yaml]
task: cube-single-task1
dataset:
  path: ../../datasets/cube-single-play.h5
agent:
  inv_temp: 1.0         # qam reproduce.py:128-140 has no cube-single; cube-double-play's value
