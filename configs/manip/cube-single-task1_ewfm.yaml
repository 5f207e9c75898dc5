# ewfm on cube-single-task1 (any task of the family: task=cube-single-taskK), offline on the play data of
# configs/manip/collect_cube-single_play.yaml; see train_base.yaml and agents/ewfm.yaml. qam's
# reproduce.py has no cube-single: the agent's cube-double values (its defaults here).
base: [train_base.yaml, agents/ewfm.yaml]
task: cube-single-task1
dataset:
  path: ../../datasets/cube-single-play.h5
