# Shared by the point-maze training configs: the comparison protocol of the README's table.
# Every agent gets the same gradient steps (runner.steps), batch, networks (configs/pointmaze/
# agents/) and data; 50-episode evaluations; the headline is the mean success of the last 3
# evaluations (OGBench's convention, scripts/aggregate). CPU-sized: chunks of 5 (the paper's
# maze setting has none, horizon 1: configs/pointmaze/paper/), because with one step per
# backup the value of the goal does not reach the start within this machine's step budget
# (QC at horizon 1: success 0.00 at every evaluation up to 4000 steps on medium, 2 seeds).
# 20 000 steps: OTQL on medium takes off between 10 000 and 18 000 (docs/results.md, the pilot);
# the 4000-step table of docs/results.md was made with runner.steps=4000 runner.eval_every=1000.
base: ../base.yaml
runner:
  mode: offline
  steps: 20000
  batch: 256
  horizon: 5
  gamma: 0.99
  log_every: 500
  eval_every: 2000
  eval_episodes: 50
  checkpoint_every: 2000
