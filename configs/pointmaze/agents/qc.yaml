# QC's best-of-N (ColinQiyangLi/qc: N 32, NFE 10), on chunks of 5 in the CPU-sized table; at
# the paper-scale configs' horizon 1 it is QC's best-of-N without chunking ("BFN" in the QC
# paper's terms); rho 0.5 as the paper's protocol (qc's own runs aggregate by the mean,
# rho 0: a deviation, kept so that QC's target is as pessimistic as OTQL's, EWFM's and DSRL's).
agent:
  name: qc
  num_samples: 32
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  flow: {hidden: [256, 256, 256], nfe: 10, clip: true}
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 0.5}
