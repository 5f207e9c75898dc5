# flow_bc, the base flow: CFM with the independent coupling, Euler NFE 10 at inference; the same
# network as OTQL's flow.
agent:
  name: flow_bc
  lr: 3.0e-4
  flow: {hidden: [256, 256, 256], nfe: 10, clip: true}
  coupling: {kind: independent}
