# EWFM (lambda 1.0, w_max 20, NFE 10) online post-training on open-microwave, the
# paper's simulated online protocol, as open-microwave_otql_online.yaml (the same base flow, 2000
# base-policy steps, 8000 env steps at 10 updates per chunk of 10, half demos / half online,
# K = 2, rho 0, batch 256, lr 3e-4, EMA 5e-3); only the agent differs.
base: [train_base.yaml, agents/ewfm.yaml]
task: open-microwave
dataset:
  path: ../../datasets/open-microwave-demos.h5
agent:
  base_checkpoint: ""   # agent.base_checkpoint=runs/.../open-microwave/flow_bc/seed0/checkpoints/step_3000.pt
  lambda: 1.0            # paper's online table: EWFM lambda 1.0, w_max 20, NFE 10
  w_max: 20.0
  flow: {nfe: 10}
  critic: {num_critics: 2, rho: 0.0}
runner:
  mode: offline_to_online
  steps: 0
  horizon: 10
  offline_ratio: 0.5
  eval_every: 1000
  checkpoint_every: 1000
  online:
    env_steps: 10000
    warmup_steps: 2000
    num_envs: 1
    utd: 10
    capacity: 100000
