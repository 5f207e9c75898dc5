# `otql bench update --config configs/bench/update_actor.yaml --agent NAME` for the agents with
# an actor network instead of a flow (rebrac, qsm, dac): configs/bench/update.yaml's setting
# (batch 256, 4x256 networks, K = 2 critics, H = 5, 2-D actions) with agent.actor_hidden.
base: ../base.yaml
obs_dim: 2
act_dim: 2
horizon: 5
batch: 256
warmup: 5
steps: 30
thread_counts: [1, 2]
gemm_width: 256
peers:
  enabled: false
  python: /usr/bin/python3
agent:
  name: rebrac
  actor_hidden: [256, 256, 256, 256]
  critic:
    num_critics: 2
    hidden: [256, 256, 256, 256]
