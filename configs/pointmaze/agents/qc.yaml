# QC's best-of-N (ColinQiyangLi/qc: N 32, NFE 10). At horizon 1 (the maze protocol) there is
# no chunk, so this is the best-of-N critic steering of QC without its chunking ("BFN" in the
# QC paper's terms); rho 0.5 as the paper's protocol (qc's own runs aggregate by the mean,
# rho 0: a deviation, kept so that QC's target is as pessimistic as OTQL's, EWFM's and DSRL's).
agent:
  name: qc
  num_samples: 32
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  flow: {hidden: [256, 256, 256], nfe: 10, clip: true}
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 0.5}
