# Shared by the manipulation training configs (offline, OGBench protocol sized for this CPU):
# equal gradient steps, batch and networks for every agent; chunks of H = 5 (the paper chunks the
# cube/scene/puzzle families); gamma 0.99; 50-episode evaluations, headline = mean success of the
# last 3 evaluations (scripts/aggregate). The paper runs 1M steps with 4x512 MLPs and K = 10
# critics; this variant: 3x256 flow, 2 x 4x256 critics, `runner.steps` sized per experiment.
base: ../base.yaml
runner:
  mode: offline
  steps: 10000
  batch: 256
  horizon: 5
  gamma: 0.99
  log_every: 500
  eval_every: 2000
  eval_episodes: 50
  checkpoint_every: 2000
