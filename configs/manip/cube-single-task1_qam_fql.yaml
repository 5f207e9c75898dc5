base: [train_base.yaml, agents/qam_fql.yaml]
task: cube-single-task1
dataset:
  path: ../../datasets/cube-single-play.h5
agent:
  inv_temp: 1.0         # qam reproduce.py:154-166 has no cube-single; cube-double-play's values
  fql_alpha: 0.0        # (fql_alpha 0 there: QAM-F is QAM on cube-double)
