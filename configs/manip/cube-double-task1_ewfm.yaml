# ewfm on cube-double-task1 (any task of the family: task=cube-double-taskK), offline on the play data of
# configs/manip/collect_cube-double_play.yaml; see train_base.yaml and agents/ewfm.yaml.
base: [train_base.yaml, agents/ewfm.yaml]
task: cube-double-task1
dataset:
  path: ../../datasets/cube-double-play.h5
