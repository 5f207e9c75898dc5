# The paper's network scale for flow_bc: 4x512 MLPs, K = 10 critics (its offline settings, all agents).
agent:
  flow: {hidden: [512, 512, 512, 512]}
