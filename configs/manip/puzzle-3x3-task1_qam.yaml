base: [train_base.yaml, agents/qam.yaml]
task: puzzle-3x3-task1
dataset:
  path: ../../datasets/puzzle-3x3-play.h5
agent:
  inv_temp: 3.0         # qam reproduce.py:128-140, puzzle-3x3-play-sparse
runner:
  sparse_reward: true   # qc README:39 and qam reproduce.py set --sparse for scene and puzzle-3x3
