# Shared by the point-maze training configs.
base: ../base.yaml
runner:
  mode: offline
  batch: 256
  horizon: 5
  gamma: 0.99
  log_every: 500
  eval_every: 2000
  eval_episodes: 20
  checkpoint_every: 2000
