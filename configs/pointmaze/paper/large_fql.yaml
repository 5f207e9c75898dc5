# fql on pointmaze-large at the paper's scale (4x512 networks, K = 10 critics, 1M gradient steps,
# evaluations every 50k): not run on this 2-core machine (see the README's budget note).
base: [../large_fql.yaml, agents/fql.yaml]
runner:
  horizon: 1             # the paper: no chunking on the mazes
  steps: 1000000
  eval_every: 50000
  checkpoint_every: 50000
  log_every: 5000
