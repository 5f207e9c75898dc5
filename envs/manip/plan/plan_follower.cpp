#include "envs/manip/plan/plan_follower.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "envs/manip/plan/smoothing.h"

namespace otql::manip::plan {

void add_plan_noise(std::vector<Sample>& plan, double level, double smoothing, std::mt19937_64& rng) {
  if (!(level > 0) || plan.empty()) return;
  std::normal_distribution<double> g(0.0, 1.0);
  const size_t n = plan.size();
  std::vector<std::vector<double>> noise(5, std::vector<double>(n));
  for (size_t i = 0; i < n; ++i)
    for (size_t d = 0; d < 5; ++d) noise[d][i] = g(rng) * kActionScale[d] * level;
  for (size_t d = 0; d < 5; ++d) {
    const auto s = gaussian_filter1d(noise[d], smoothing);
    for (size_t i = 0; i < n; ++i) plan[i][d] += s[i];
  }
}

std::vector<Sample> build_plan(const std::vector<Keyframe>& k, const PlanNoise& noise, std::mt19937_64& rng) {
  auto plan = sample_plan(k, kControlDt);
  add_plan_noise(plan, noise.level, noise.smoothing, rng);
  return plan;
}

void PlanFollower::start(std::vector<Sample> plan, double t_start) {
  if (plan.empty()) throw std::invalid_argument("plan: no samples");
  plan_ = std::move(plan);
  t_start_ = t_start;
  done_ = false;
}

int PlanFollower::index(double t) const { return int(std::floor((t - t_start_ + kIndexEps) / kControlDt)); }

void PlanFollower::action(const Effector& e, double t, double a[5]) {
  if (plan_.empty()) throw std::logic_error("plan: action before start");
  int idx = index(t);
  if (idx >= int(plan_.size()) - 1) {  // plan_oracle.py:113-115
    idx = int(plan_.size()) - 1;
    done_ = true;
  }
  idx = std::max(idx, 0);
  const Sample& p = plan_[size_t(idx)];
  const double cur[5] = {e.pos[0], e.pos[1], e.pos[2], e.yaw, e.opening};
  for (int k = 0; k < 5; ++k) a[k] = std::clamp((p[size_t(k)] - cur[k]) / kActionScale[k], -1.0, 1.0);
}

}  // namespace otql::manip::plan
