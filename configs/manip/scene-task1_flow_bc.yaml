# flow_bc on scene-task1 (any task of the family: task=scene-taskK), offline on the play data of
# configs/manip/collect_scene_play.yaml; see train_base.yaml and agents/flow_bc.yaml.
base: [train_base.yaml, agents/flow_bc.yaml]
task: scene-task1
dataset:
  path: ../../datasets/scene-play.h5
runner:
  sparse_reward: true   # qc README:39 and qam reproduce.py set --sparse for scene and puzzle-3x3
