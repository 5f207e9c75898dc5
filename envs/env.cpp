#include "envs/env.h"

#include <algorithm>

namespace otql {

void Trace::clear() {
  obs.clear(), act.clear(), next_obs.clear(), reward.clear(), terminal.clear(), end.clear();
}

void Trace::append(const Trace& o) {
  obs.insert(obs.end(), o.obs.begin(), o.obs.end());
  act.insert(act.end(), o.act.begin(), o.act.end());
  next_obs.insert(next_obs.end(), o.next_obs.begin(), o.next_obs.end());
  reward.insert(reward.end(), o.reward.begin(), o.reward.end());
  terminal.insert(terminal.end(), o.terminal.begin(), o.terminal.end());
  end.insert(end.end(), o.end.begin(), o.end.end());
}

ChunkResult run_chunk(Env& env, const float* actions, int horizon, double gamma, float* obs, Trace* trace) {
  ChunkResult r;
  double discount = 1;
  const auto& as = env.action_space();
  const int adim = as.dim, odim = env.observation_space().dim;
  for (int i = 0; i < horizon; ++i) {
    if (trace) {
      trace->obs.insert(trace->obs.end(), obs, obs + odim);
      for (int k = 0; k < adim; ++k)
        trace->act.push_back(std::clamp(actions[i * adim + k], as.low[size_t(k)], as.high[size_t(k)]));
    }
    const StepResult s = env.step(actions + i * adim, obs);
    if (trace) {
      trace->next_obs.insert(trace->next_obs.end(), obs, obs + odim);
      trace->reward.push_back(float(s.reward));
      trace->terminal.push_back(s.terminated);
      trace->end.push_back(s.terminated || s.truncated);
    }
    r.discounted_reward += discount * s.reward;
    discount *= gamma;
    r.steps = i + 1;
    r.success |= s.success;
    r.unstable |= s.unstable;
    if (s.terminated || s.truncated) {
      r.terminated = s.terminated;
      r.truncated = s.truncated;
      break;
    }
  }
  return r;
}

}  // namespace otql
