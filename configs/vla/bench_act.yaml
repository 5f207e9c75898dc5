# Issue 16 §3: inference time of the VLA policy (the frozen backbone once per action, then NFE
# Euler steps of the action head on the cached prefix keys/values), batch 1, one core:
#   otql bench act --config configs/vla/bench_act.yaml                 (chunk 10)
#   otql bench act --config configs/vla/bench_act.yaml horizon=50      (chunk 50)
# The OTQL stage's policy (N 1: the head's Euler sample, no ranking; flow_bc acts the same).
base: ../base.yaml
threads: 1
obs_dim: 12          # open-microwave's state
act_dim: 4
horizon: 10
vla: {backbone: backbones/vla-backbone.pt}
vla_image_size: 32
vla_cameras: 1
nfes: [3, 10]
samples: [1]
batches: [1]
seconds_per_setting: 2.0
min_repeats: 200
peers: {enabled: false}
agent:
  name: otql
  critic: {num_critics: 2, hidden: [256, 256]}
  flow:
    architecture: action_head
    head: {d_model: 64, heads: 4, layers: 4, token_dim: 64}
