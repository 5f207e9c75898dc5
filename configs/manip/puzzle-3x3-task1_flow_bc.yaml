# flow_bc on puzzle-3x3-task1 (any task of the family: task=puzzle-3x3-taskK), offline on the play data of
# configs/manip/collect_puzzle-3x3_play.yaml; see train_base.yaml and agents/flow_bc.yaml.
base: [train_base.yaml, agents/flow_bc.yaml]
task: puzzle-3x3-task1
dataset:
  path: ../../datasets/puzzle-3x3-play.h5
runner:
  sparse_reward: true   # as every puzzle-3x3 agent (flow_bc never reads rewards)
