# Stage 1 (issue 16): SFT of the action head only (the backbone frozen), chunk 10, NFE 10, on 10
# oracle demonstrations of open-microwave (held out of pretraining), from 32x32 pixels + the
# instruction + the state. Then 50 evaluation episodes.
#   otql train --config configs/vla/sft.yaml --out runs/vla/sft
base: [../manip/train_base.yaml, ../manip/agents/flow_bc.yaml]
threads: 1
task: open-microwave
obs_mode: pixels
image_size: 32
cameras: [front]
dataset:
  path: ../../datasets/vla-open-microwave-demos10.h5
vla:
  backbone: ../../backbones/vla-backbone.pt
  augment_pad: 2
agent:
  lr: 1.0e-4        # SmolVLA's actor lr in the paper's real-robot runs
  flow:
    architecture: action_head
    nfe: 10
    head: {d_model: 64, heads: 4, layers: 4, token_dim: 64}
runner:
  steps: 2000
  batch: 64
  horizon: 10
  log_every: 100
  eval_every: 2000
  eval_episodes: 50
  checkpoint_every: 2000
