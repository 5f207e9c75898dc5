# The paper's network scale for fql: 4x512 MLPs, K = 10 critics (its offline settings, all agents).
agent:
  flow: {hidden: [512, 512, 512, 512]}
  critic: {num_critics: 10, hidden: [512, 512, 512, 512]}
  actor_hidden: [512, 512, 512, 512]
