# The paper's network scale for fql: 4x512 MLPs, K = 10 critics (its offline settings, all agents).
# rho 0.5 as the paper's protocol: with K = 10, rho 1 would no longer be the min of the heads.
agent:
  flow: {hidden: [512, 512, 512, 512]}
  critic: {num_critics: 10, hidden: [512, 512, 512, 512], rho: 0.5}
  actor_hidden: [512, 512, 512, 512]
