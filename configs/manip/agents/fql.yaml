# FQL on chunks of 5 = QC-FQL (ColinQiyangLi/qc agents/acfql.py; qam agents/fql.py, which the
# paper's FQL column follows). alpha 300 for cube/scene (seohongpark/fql README; qam
# experiments/reproduce.py:104-105); puzzle-3x3 too (reproduce.py:103, 300; fql README:102 and the
# paper's appendix say 1000: the issue's rule takes qam's value for qam's agents). Target mean - 0.5 std as qam's fql.py:34 (rho 0.5, the paper's
# setting for these families; seohongpark/fql aggregates by the mean). Flow NFE 10 for the
# distillation target (fql.py:265). CPU-sized networks as every agent here (train_base.yaml).
agent:
  name: fql
  alpha: 300.0
  normalize_q_loss: false
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  actor_hidden: [256, 256, 256]
  flow: {hidden: [256, 256, 256], nfe: 10, clip: true}
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 0.5}
