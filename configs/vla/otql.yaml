# Stage 3 (issue 16): OTQL from the SFT head on the 10 demos + the 30 rollouts (semi-offline, as
# the paper's SmolVLA run), the critic ensemble on the frozen backbone's features + the state,
# the head steered by wCOT, NFE 3; then 50 evaluation episodes (the same seeds as stage 1's).
# The paper's SmolVLA settings: batch 64, actor lr 1e-4, critic lr 3e-4, K 2, rho 0, lambda 1,
# w_max 10, N 1, NFE 3.
#   otql train --config configs/vla/otql.yaml --out runs/vla/otql \
#     agent.base_checkpoint=runs/vla/sft/checkpoints/step_2000.pt
base: [../manip/train_base.yaml, ../manip/agents/otql.yaml]
threads: 1
task: open-microwave
obs_mode: pixels
image_size: 32
cameras: [front]
dataset:
  path: ../../datasets/vla-open-microwave-demos10.h5
  extra_paths: ../../[datasets/vla-open-microwave-rollouts30.h5]
vla:
  backbone: ../../backbones/vla-backbone.pt
  augment_pad: 2
agent:
  base_checkpoint: ""
  actor_lr: 1.0e-4
  critic_lr: 3.0e-4
  num_samples: 1
  num_value_samples: 2
  flow:
    architecture: action_head
    nfe: 3
    head: {d_model: 64, heads: 4, layers: 4, token_dim: 64}
  critic: {num_critics: 2, hidden: [256, 256], rho: 0.0}
  coupling: {lambda: 1.0, w_max: 10.0}
runner:
  mode: offline
  steps: 2000
  batch: 64
  horizon: 10
  sparse_reward: true
  log_every: 100
  eval_every: 2000
  eval_episodes: 50
  checkpoint_every: 2000
