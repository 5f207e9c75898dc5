# OTQL online post-training on arrange-boxes, the paper's simulated online protocol
# (../shared/paper-results.md, "Online post-training in simulation"): a base flow trained on the
# demonstrations (agent.base_checkpoint = a checkpoint of arrange-boxes_flow_bc.yaml), 2000
# environment steps of the base policy into the buffer, then 8000 environment steps with 10
# updates per executed chunk of 10 (8000 gradient steps in all, read as the paper's "8000
# training steps at UTD 10"), half of each batch from the demonstrations, half from the buffer.
# Paper settings: batch 256, gamma 0.99, lr 3e-4, EMA 5e-3, K = 2 critics, rho = 0,
# OTQL lambda 1.5, w_max 10, N 5, NFE 3. Flow 3x256 (the base's shape), critics 4x256 as the paper.
base: [train_base.yaml, agents/otql.yaml]
task: arrange-boxes
dataset:
  path: ../../datasets/arrange-boxes-demos.h5
agent:
  base_checkpoint: ""   # agent.base_checkpoint=runs/.../arrange-boxes/flow_bc/seed0/checkpoints/step_3000.pt
  num_samples: 5
  flow: {nfe: 3}
  critic: {num_critics: 2, rho: 0.0}
  coupling: {lambda: 1.5, w_max: 10.0}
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
