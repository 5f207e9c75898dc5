base: [train_base.yaml, agents/rebrac.yaml]
task: cube-single-task1
dataset:
  path: ../../datasets/cube-single-play.h5
agent:
  alpha_actor: 0.01     # qam reproduce.py:167-179 has no cube-single; cube-double-play's values
  actor_noise: 0.0
