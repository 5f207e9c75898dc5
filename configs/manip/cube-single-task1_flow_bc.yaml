# flow_bc on cube-single-task1 (any task of the family: task=cube-single-taskK), offline on the play data of
# configs/manip/collect_cube-single_play.yaml; see train_base.yaml and agents/flow_bc.yaml.
base: [train_base.yaml, agents/flow_bc.yaml]
task: cube-single-task1
dataset:
  path: ../../datasets/cube-single-play.h5
