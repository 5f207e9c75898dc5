# QAM-E (ColinQiyangLi/qam agents/qam.py with edit_scale > 0; reproduce.py's QAM_EDIT) at the CPU
# size of agents/qam.yaml, whose keys it keeps: an EXPO edit policy (tanh Gaussian over [s, a],
# hidden sizes of the flow as qam's actor_hidden_dims, qam.py:372-376; target entropy −0.5·D,
# qam.py:445) on the fine flow's samples. edit.scale 0.1: reproduce.py:141-153's value on most
# domains (the task configs set theirs; on cube-double and scene reproduce.py sets 0, which is QAM).
base: qam.yaml
agent:
  name: qam_edit
  edit: {scale: 0.1, hidden: [256, 256, 256], target_entropy_multiplier: 0.5, lr: 3.0e-4}
