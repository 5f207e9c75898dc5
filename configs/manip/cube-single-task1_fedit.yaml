base: [train_base.yaml, agents/fedit.yaml]
task: cube-single-task1
dataset:
  path: ../../datasets/cube-single-play.h5
agent:
  edit: {scale: 0.2}    # qam reproduce.py:89-101 has no cube-single; cube-double-play's value
