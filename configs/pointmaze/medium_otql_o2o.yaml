# OTQL offline→online on pointmaze-medium-task1: 4000 offline steps on the navigate data,
# then 20 000 environment steps (one env, one update per executed chunk; half of each batch
# from the dataset). About 8000 updates in all (~9 min on one core).
base: medium_otql.yaml
runner:
  mode: offline_to_online
  steps: 4000
  online:
    env_steps: 20000
    warmup_steps: 0
    num_envs: 1
    utd: 1
    capacity: 100000
