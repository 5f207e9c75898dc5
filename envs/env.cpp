#include "envs/env.h"

#include <algorithm>
#include <stdexcept>

namespace otql {

void Env::enable_pixels(int, const std::vector<std::string>&, int) {
  throw std::invalid_argument(name() + ": obs_mode pixels needs a task with cameras (the manipulation tasks)");
}

void Trace::clear() {
  obs.clear(), act.clear(), next_obs.clear(), reward.clear(), terminal.clear(), end.clear();
  images.clear(), next_images.clear();
}

void Trace::append(const Trace& o) {
  obs.insert(obs.end(), o.obs.begin(), o.obs.end());
  act.insert(act.end(), o.act.begin(), o.act.end());
  next_obs.insert(next_obs.end(), o.next_obs.begin(), o.next_obs.end());
  reward.insert(reward.end(), o.reward.begin(), o.reward.end());
  terminal.insert(terminal.end(), o.terminal.begin(), o.terminal.end());
  end.insert(end.end(), o.end.begin(), o.end.end());
  images.insert(images.end(), o.images.begin(), o.images.end());
  next_images.insert(next_images.end(), o.next_images.begin(), o.next_images.end());
}

ChunkResult run_chunk(Env& env, const float* actions, int horizon, double gamma, float* obs, Trace* trace) {
  ChunkResult r;
  double discount = 1;
  const auto& as = env.action_space();
  const int adim = as.dim, odim = env.observation_space().dim;
  const int64_t img = trace ? env.image_bytes() : 0;
  const auto append_frames = [&](std::vector<uint8_t>& to) {
    to.resize(to.size() + size_t(img));
    env.write_image(to.data() + to.size() - size_t(img));
  };
  for (int i = 0; i < horizon; ++i) {
    if (trace) {
      if (img > 0) append_frames(trace->images);
      trace->obs.insert(trace->obs.end(), obs, obs + odim);
      for (int k = 0; k < adim; ++k)
        trace->act.push_back(std::clamp(actions[i * adim + k], as.low[size_t(k)], as.high[size_t(k)]));
    }
    const StepResult s = env.step(actions + i * adim, obs);
    if (trace) {
      trace->next_obs.insert(trace->next_obs.end(), obs, obs + odim);
      if (img > 0) append_frames(trace->next_images);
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
