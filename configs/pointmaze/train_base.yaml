# Shared by the point-maze training configs: the comparison protocol of the README's table.
# Every agent gets the same gradient steps (runner.steps), batch, networks (configs/pointmaze/
# agents/) and data; 50-episode evaluations; the headline is the mean success of the last 3
# evaluations (OGBench's convention, scripts/aggregate). No action chunking on the mazes
# (horizon 1), as the paper's maze setting.
base: ../base.yaml
runner:
  mode: offline
  steps: 4000
  batch: 256
  horizon: 1
  gamma: 0.99
  log_every: 500
  eval_every: 1000
  eval_episodes: 50
  checkpoint_every: 1000
