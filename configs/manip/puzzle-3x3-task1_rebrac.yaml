base: [train_base.yaml, agents/rebrac.yaml]
task: puzzle-3x3-task1
dataset:
  path: ../../datasets/puzzle-3x3-play.h5
agent:
  alpha_actor: 0.1      # qam reproduce.py:167-179, puzzle-3x3-play-sparse
  actor_noise: 0.0
runner:
  sparse_reward: true   # qc README:39 and qam reproduce.py set --sparse for scene and puzzle-3x3
