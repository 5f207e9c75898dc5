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

void PlanFollower::start(std::vector<Sample> plan, double t_start, std::vector<Sample> clean) {
  if (plan.empty()) throw std::invalid_argument("plan: no samples");
  if (!clean.empty() && clean.size() != plan.size()) throw std::invalid_argument("plan: clean plan of another length");
  plan_ = std::move(plan);
  clean_ = std::move(clean);
  t_start_ = t_start;
  done_ = false;
}

int PlanFollower::index(double t) const { return int(std::floor((t - t_start_ + kIndexEps) / kControlDt)); }

int PlanFollower::clamped_index(double t) const { return std::clamp(index(t), 0, int(plan_.size()) - 1); }

namespace {
void normalized(const Sample& p, const Effector& e, double a[5]) {
  const double cur[5] = {e.pos[0], e.pos[1], e.pos[2], e.yaw, e.opening};
  for (int k = 0; k < 5; ++k) a[k] = std::clamp((p[size_t(k)] - cur[k]) / kActionScale[k], -1.0, 1.0);
}
}  // namespace

void PlanFollower::action(const Effector& e, double t, double a[5]) {
  if (plan_.empty()) throw std::logic_error("plan: action before start");
  if (index(t) >= int(plan_.size()) - 1) done_ = true;  // plan_oracle.py:113-115: hold the last sample
  normalized(plan_[size_t(clamped_index(t))], e, a);
}

void PlanFollower::noiseless_action(const Effector& e, double t, double a[5]) const {
  if (plan_.empty()) throw std::logic_error("plan: action before start");
  normalized((clean_.empty() ? plan_ : clean_)[size_t(clamped_index(t))], e, a);
}

}  // namespace otql::manip::plan
