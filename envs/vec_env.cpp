#include "envs/vec_env.h"

#include <stdexcept>

#include "envs/registry.h"

namespace otql {

VecEnv::VecEnv(const std::string& task, int64_t num_envs, int threads, const PixelSpec& pixels)
    : threads_(std::max(1, threads)) {
  if (num_envs < 1) throw std::invalid_argument("vectorized env: need at least one env");
  for (int64_t e = 0; e < num_envs; ++e) {
    envs_.push_back(make_task(task));
    if (pixels.enabled()) envs_.back()->enable_pixels(pixels.size, pixels.cameras);
  }
}

void VecEnv::run_chunks(const float* actions, int horizon, double gamma, const std::vector<char>& active, float* obs,
                        std::vector<ChunkResult>& results, std::vector<Trace>* traces) {
  const int64_t E = size(), chunk = int64_t(horizon) * act_dim(), od = obs_dim();
  results.resize(size_t(E));
  if (traces) traces->resize(size_t(E));
  // Dynamic schedule: episodes end at different times, so active envs are unevenly spread.
#pragma omp parallel for schedule(dynamic, 4) num_threads(threads_) if (threads_ > 1 && E > 1)
  for (int64_t e = 0; e < E; ++e) {
    if (!active[size_t(e)]) continue;
    results[size_t(e)] = run_chunk(*envs_[size_t(e)], actions + e * chunk, horizon, gamma, obs + e * od,
                                   traces ? &(*traces)[size_t(e)] : nullptr);
  }
}

}  // namespace otql
