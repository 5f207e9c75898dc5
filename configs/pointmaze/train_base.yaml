# Shared by the point-maze training configs: the comparison protocol of the README's table.
# Every agent gets the same gradient steps (runner.steps), batch, networks (configs/pointmaze/
# agents/) and data; 50-episode evaluations; the headline is the mean success of the last 3
# evaluations (OGBench's convention, scripts/aggregate). CPU-sized: chunks of 5 (the paper's
# maze setting has none, horizon 1: configs/pointmaze/paper/), because with one step per
# backup the value of the goal does not reach the start within this machine's step budget
# (QC at horizon 1: success 0.00 at every evaluation up to 4000 steps on medium, 2 seeds).
base: ../base.yaml
runner:
  mode: offline
  steps: 4000
  batch: 256
  horizon: 5
  gamma: 0.99
  log_every: 500
  eval_every: 1000
  eval_episodes: 50
  checkpoint_every: 1000
