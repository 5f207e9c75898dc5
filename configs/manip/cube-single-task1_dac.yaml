base: [train_base.yaml, agents/dac.yaml]
task: cube-single-task1
dataset:
  path: ../../datasets/cube-single-play.h5
agent:
  alpha: 3.0            # qam reproduce.py:206-218 has no cube-single; cube-double-play's value
