# Shared by the humanoidmaze training configs (offline, OGBench protocol sized for this CPU), as
# configs/antmaze/train_base.yaml: equal gradient steps, batch and networks for every agent;
# 50-episode evaluations, headline = mean success of the last 3 (scripts/aggregate). The paper:
# horizon 1, 1M steps, 4x512, K = 10, gamma 0.995, rho 0 on humanoidmaze (configs/humanoidmaze/paper/).
# Needs navigate data made with a humanoid walking expert, which this 2-core machine cannot train
# (docs/locomotion.md: about 360 h of SAC updates at the measured rate).
base: ../base.yaml
runner:
  mode: offline
  steps: 20000
  batch: 256
  horizon: 1
  gamma: 0.995
  log_every: 500
  eval_every: 2000
  eval_episodes: 50
  checkpoint_every: 2000
