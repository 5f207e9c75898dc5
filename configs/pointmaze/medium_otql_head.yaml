# OTQL on pointmaze-medium-task1 with a SmolVLA-style action head as the flow (a transformer
# with one token per chunk step, cross-attention to the observation, causal self-attention)
# instead of the MLP. The backbone is none here: the normalized 2-D position is the prefix
# token; `head.backbone: FILE.pt` would read it through a frozen TorchScript encoder.
base: medium_otql.yaml
agent:
  flow:
    architecture: action_head
    head:
      d_model: 32         # small enough for CPU: 18 updates/s on 2 threads (64 x 4 layers: 5.6)
      heads: 4
      layers: 2
      mlp_ratio: 4
      causal: true
