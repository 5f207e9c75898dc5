# DAC (ColinQiyangLi/qam agents/dcgql.py at f93efd2, actor_loss_type dac) at the CPU size of
# agents/qsm.yaml, whose keys it keeps: clip_sampler_before true / after false and alpha per
# domain as reproduce.py:206-218 (the task configs set alpha).
base: qsm.yaml
agent:
  name: dac
  actor_loss: dac
  clip_sampler_before: true
  clip_sampler_after: false
  alpha: 1.0
