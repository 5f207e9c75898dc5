#include "envs/manip/plan/keyframes.h"

#include <algorithm>
#include <stdexcept>

namespace otql::manip::plan {

Sample sample_at(const std::vector<Keyframe>& k, double t) {
  if (k.size() < 2) throw std::invalid_argument("plan: at least two keyframes");
  // The segment [t_s, t_s+1] holding t: s = searchsorted(times, t, 'right') − 1 (plan_oracle.py:77),
  // kept inside the keyframes.
  size_t s = size_t(std::upper_bound(k.begin(), k.end(), t, [](double v, const Keyframe& f) { return v < f.t; }) -
                    k.begin());
  s = std::clamp<size_t>(s == 0 ? 0 : s - 1, 0, k.size() - 2);
  const Keyframe &a = k[s], &b = k[s + 1];
  const double alpha = std::clamp((t - a.t) / (b.t - a.t), 0.0, 1.0);  // plan_oracle.py:78-79
  Sample out{};
  for (int i = 0; i < 3; ++i) out[size_t(i)] = a.pose.pos[size_t(i)] + alpha * (b.pose.pos[size_t(i)] - a.pose.pos[size_t(i)]);
  out[3] = yaw_of(interpolate(a.pose.rot, b.pose.rot, alpha));  // plan_oracle.py:80,88
  out[4] = a.grasp + alpha * (b.grasp - a.grasp);
  return out;
}

std::vector<Sample> sample_plan(const std::vector<Keyframe>& k, double dt) {
  for (size_t i = 1; i < k.size(); ++i)
    if (!(k[i].t > k[i - 1].t)) throw std::invalid_argument("plan: keyframe times must increase");
  std::vector<Sample> plan;
  for (double t = 0.0; t < k.back().t; t += dt) plan.push_back(sample_at(k, t));  // plan_oracle.py:84-91
  return plan;
}

}  // namespace otql::manip::plan
