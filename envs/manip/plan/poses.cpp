#include "envs/manip/plan/poses.h"

#include <cmath>

namespace otql::manip::plan {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

Pose above(const Pose& p, double h) {
  Pose q = p;
  q.pos[2] += h;
  return q;
}

double yaw_0_2pi(const Pose& p) {
  const double y = yaw_of(p.rot);
  return y < 0.0 ? y + 2 * kPi : y;
}

Pose shortest_yaw(double eff_yaw, double obj_yaw, const std::array<double, 3>& pos, int n) {
  double best = obj_yaw, best_d = INFINITY;
  for (int i = -n; i <= n; ++i) {
    const double s = i * 2 * kPi / n + obj_yaw;
    const double d = std::abs(eff_yaw - s);
    if (d < best_d) best_d = d, best = s;  // strict: np.argmin keeps the first minimum
  }
  return pose_from(pos, best);
}

Pose random_final_pose(const ArmBox& box, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::array<double, 3> p{};
  for (int k = 0; k < 3; ++k) p[size_t(k)] = box.low[size_t(k)] + (box.high[size_t(k)] - box.low[size_t(k)]) * u(rng);
  const double yaw = -kPi + 2 * kPi * u(rng);
  return pose_from(p, yaw);
}

}  // namespace otql::manip::plan
