base: [train_base.yaml, agents/qam_edit.yaml]
task: cube-single-task1
dataset:
  path: ../../datasets/cube-single-play.h5
agent:
  inv_temp: 1.0         # qam reproduce.py:141-153 has no cube-single; cube-double-play's values
  edit: {scale: 0.0}    # (edit_scale 0 there: QAM-E is QAM on cube-double)
