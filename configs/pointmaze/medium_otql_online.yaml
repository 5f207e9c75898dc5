# OTQL online from a base flow: base_checkpoint is a flow_bc checkpoint of the same flow
# shape (e.g. runs/.../flow_bc/seed0/checkpoints/step_20000.pt), the dataset only gives the
# normalization statistics; 5000 warm-up steps of the base policy, then one update per chunk.
base: medium_otql.yaml
agent:
  base_checkpoint: ""   # set on the command line: agent.base_checkpoint=PATH
runner:
  mode: online
  online:
    env_steps: 30000
    warmup_steps: 5000
    num_envs: 1
    utd: 1
    capacity: 100000
