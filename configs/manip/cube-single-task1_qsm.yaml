base: [train_base.yaml, agents/qsm.yaml]
task: cube-single-task1
dataset:
  path: ../../datasets/cube-single-play.h5
agent:
  inv_temp: 1.0         # qam reproduce.py:193-205 has no cube-single; cube-double-play's values
  alpha: 10.0
