base: [train_base.yaml, agents/cgql.yaml]
task: cube-single-task1
dataset:
  path: ../../datasets/cube-single-play.h5
agent:
  inv_temp: 10.0        # qam reproduce.py:37-49 has no cube-single; cube-double-play's values
  guidance_coef: 0.01
