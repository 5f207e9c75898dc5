# Shared by the antmaze training configs (offline, OGBench protocol sized for this CPU): equal
# gradient steps, batch and networks for every agent; 50-episode evaluations, headline = mean
# success of the last 3 (scripts/aggregate). The paper: horizon 1 on the mazes, 1M steps, 4x512,
# K = 10; here 20 000 steps and the CPU-sized networks of configs/pointmaze/agents/, horizon 1
# as the paper (the point maze's CPU configs chunk by 5, which the ant tables may also need:
# see the results when they exist). gamma 0.99 (0.995 on giant: collect/train configs set it).
base: ../base.yaml
runner:
  mode: offline
  steps: 20000
  batch: 256
  horizon: 1
  gamma: 0.99
  log_every: 500
  eval_every: 2000
  eval_episodes: 50
  checkpoint_every: 2000
