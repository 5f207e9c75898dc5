# The base flow of the online open-microwave protocol: flow_bc (CFM, independent coupling) on the
# 10 scripted demonstrations of configs/manip/collect_open-microwave_demos.yaml, chunks of 10 (the
# paper chunks every method by 10 on its online tasks). Its checkpoint is the base_checkpoint of
# open-microwave_otql_online.yaml.
base: [train_base.yaml, agents/flow_bc.yaml]
task: open-microwave
dataset:
  path: ../../datasets/open-microwave-demos.h5
runner:
  steps: 3000
  horizon: 10
  eval_every: 1000
  checkpoint_every: 1000
