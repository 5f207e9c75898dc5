# Stage 2 (issue 16): 30 episodes of the SFT policy (NFE 10, pixels on; 150-step episodes of
# open-microwave, sparse reward 0 on success and -1 otherwise), the runner's `rounds` mode with
# no training, written as a dataset for stage 3. The otql agent only carries the SFT flow here
# (num_samples 1: its critic ranks nothing).
#   otql train --config configs/vla/collect_rounds.yaml --out runs/vla/rounds \
#     agent.base_checkpoint=runs/vla/sft/checkpoints/step_2000.pt
base: [../manip/train_base.yaml, ../manip/agents/otql.yaml]
threads: 1
task: open-microwave
obs_mode: pixels
image_size: 32
cameras: [front]
dataset:
  path: ../../datasets/vla-open-microwave-demos10.h5
vla:
  backbone: ../../backbones/vla-backbone.pt
agent:
  base_checkpoint: ""
  num_samples: 1
  flow:
    architecture: action_head
    nfe: 10
    head: {d_model: 64, heads: 4, layers: 4, token_dim: 64}
  critic: {num_critics: 2, rho: 0.0}
runner:
  mode: rounds
  steps: 0
  batch: 64
  horizon: 10
  sparse_reward: true
  eval_episodes: 1     # the SFT policy's evaluation is stage 1's; this stage collects
  online: {capacity: 20000}
  rounds:
    episodes_per_round: 30
    steps_per_round: 0
    total_episodes: 30
    save_rollouts: ../../datasets/vla-open-microwave-rollouts30.h5
