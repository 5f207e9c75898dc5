base: [train_base.yaml, agents/ifql.yaml]
task: cube-single-task1
dataset:
  path: ../../datasets/cube-single-play.h5
agent:
  kappa: 0.9            # qam reproduce.py:24-36 has no cube-single; cube-double-play's value
