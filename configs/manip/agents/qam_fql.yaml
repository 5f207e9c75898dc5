# QAM-F (ColinQiyangLi/qam agents/qam.py with fql_alpha > 0; reproduce.py's QAM_FQL) at the CPU
# size of agents/qam.yaml, whose keys it keeps: a one-step policy (the flow's hidden sizes, as
# qam's actor def, qam.py:367-370) distilled from the fine flow while maximizing Q; it acts and
# gives a′. fql_alpha 30: reproduce.py:154-166's value on most domains (the task configs set theirs;
# on puzzle-3x3 and cube-double reproduce.py sets 0, which is QAM itself).
base: qam.yaml
agent:
  name: qam_fql
  fql_alpha: 30.0
