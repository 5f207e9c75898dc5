# `otql bench act --config configs/bench/act.yaml`: OTQL's sampler (best of N Euler samples
# ranked by the critic) with 4x512 networks over NFE x N x batch. QC's setting is NFE 10,
# N 32 on the same sampler; OTQL's is NFE 3, N 5.
base: ../base.yaml
obs_dim: 2
act_dim: 2
horizon: 5
nfes: [1, 2, 3, 5, 10]
samples: [1, 5, 32]
batches: [1, 50]
seconds_per_setting: 0.5
agent:
  name: otql
  flow:
    hidden: [512, 512, 512, 512]
  critic:
    num_critics: 2
    hidden: [512, 512, 512, 512]
