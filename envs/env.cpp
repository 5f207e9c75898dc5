#include "envs/env.h"

namespace otql {

ChunkResult run_chunk(Env& env, const float* actions, int horizon, double gamma, float* obs) {
  ChunkResult r;
  double discount = 1;
  const int adim = env.action_space().dim;
  for (int i = 0; i < horizon; ++i) {
    const StepResult s = env.step(actions + i * adim, obs);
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
