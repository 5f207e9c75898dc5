# FQL; with the CPU-sized table's chunks of 5 it is QC-FQL (qc agents/acfql.py), at the
# paper-scale configs' horizon 1 plain FQL. alpha 10 and q_agg = min as seohongpark/fql's
# antmaze-large command (the nearest navigation task; the reference has no point maze): with
# K = 2 critics, mean - 1.0 * std (population) is exactly the min of the two; flow NFE 10 for
# the distillation target.
agent:
  name: fql
  alpha: 10.0
  normalize_q_loss: false
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  actor_hidden: [256, 256, 256]
  flow: {hidden: [256, 256, 256], nfe: 10, clip: true}
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 1.0}
