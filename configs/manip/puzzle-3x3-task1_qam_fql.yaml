base: [train_base.yaml, agents/qam_fql.yaml]
task: puzzle-3x3-task1
dataset:
  path: ../../datasets/puzzle-3x3-play.h5
agent:
  inv_temp: 3.0         # qam reproduce.py:154-166, puzzle-3x3-play-sparse
  fql_alpha: 0.0        # (fql_alpha 0 there: QAM-F is QAM on puzzle-3x3)
runner:
  sparse_reward: true   # qc README:39 and qam reproduce.py set --sparse for scene and puzzle-3x3
