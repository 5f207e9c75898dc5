base: [train_base.yaml, agents/fedit.yaml]
task: puzzle-3x3-task1
dataset:
  path: ../../datasets/puzzle-3x3-play.h5
agent:
  edit: {scale: 0.2}    # qam reproduce.py:89-101, puzzle-3x3-play-sparse
runner:
  sparse_reward: true   # qc README:39 and qam reproduce.py set --sparse for scene and puzzle-3x3
