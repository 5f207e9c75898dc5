# The real-robot protocol on pointmaze-medium-task1: 4000 offline steps, then rounds of
# {10 episodes with the current policy, 1000 updates} until 30 episodes.
base: medium_otql.yaml
runner:
  mode: rounds
  steps: 4000
  rounds:
    episodes_per_round: 10
    steps_per_round: 1000
    total_episodes: 30
  online:
    num_envs: 10
    capacity: 100000
