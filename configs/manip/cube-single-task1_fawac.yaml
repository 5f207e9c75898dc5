base: [train_base.yaml, agents/fawac.yaml]
task: cube-single-task1
dataset:
  path: ../../datasets/cube-single-play.h5
agent:
  inv_temp: 0.8         # qam reproduce.py:115-127 has no cube-single; cube-double-play's value
