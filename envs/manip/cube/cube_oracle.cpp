#include "envs/manip/cube/cube_oracle.h"

#include <cmath>

namespace otql::manip {

namespace {
// The oracle aims well inside the success radius (0.04) so that it never stops on the edge.
constexpr double kPlaced = 0.02;
constexpr double kOccupied = 0.045;  // xy distance at which a cube blocks a target
}  // namespace

CubeOracle::CubeOracle(CubeEnv& env) : env_(env) {
  for (int i = 0; i < env.num_cubes(); ++i) skills_.emplace_back(env, env.cube_qpos(i), env.cube_body(i));
  goals_.assign(size_t(env.num_cubes()), {0, 0, 0});
  wanted_.assign(size_t(env.num_cubes()), 0);
}

void CubeOracle::set_goals(const std::vector<std::array<double, 3>>& goals) {
  goals_ = goals;
  wanted_.assign(goals_.size(), 1);
  active_ = -1;
}

void CubeOracle::set_subtask(int cube, const std::array<double, 3>& target) {
  wanted_.assign(goals_.size(), 0);
  wanted_[size_t(cube)] = 1;
  goals_[size_t(cube)] = target;
  active_ = cube;
  skills_[size_t(cube)].start(target);
}

bool CubeOracle::placed(int i) const {
  double p[3];
  env_.cube_position(i, p);
  const auto& g = goals_[size_t(i)];
  return std::hypot(p[0] - g[0], p[1] - g[1], p[2] - g[2]) < kPlaced;
}

// The first wanted, unplaced cube whose target is free (and, if stacked, supported).
int CubeOracle::choose() const {
  const int n = env_.num_cubes();
  for (int i = 0; i < n; ++i) {
    if (!wanted_[size_t(i)] || placed(i)) continue;
    const auto& g = goals_[size_t(i)];
    bool blocked = false, supported = g[2] < 0.04;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      double p[3];
      env_.cube_position(j, p);
      const double dxy = std::hypot(p[0] - g[0], p[1] - g[1]);
      if (dxy < kOccupied && std::abs(p[2] - (g[2] - 2 * kCubeHalf)) < 0.01) supported = true;
      else if (dxy < kOccupied && p[2] < g[2] + 0.01) blocked = true;  // taking the target's place
    }
    if (!blocked && supported) return i;
  }
  return -1;
}

// A spot on the table far from every cube and every target (for unblocking a swap).
std::array<double, 3> CubeOracle::free_spot(int cube) const {
  std::array<double, 3> best{0.425, 0.0, 0.02};
  double best_d = -1;
  for (double x = 0.30; x <= 0.551; x += 0.025)
    for (double y = -0.25; y <= 0.251; y += 0.025) {
      double d = 1e9;
      for (int j = 0; j < env_.num_cubes(); ++j) {
        double p[3];
        env_.cube_position(j, p);
        if (j != cube) d = std::min(d, std::hypot(p[0] - x, p[1] - y));
        d = std::min(d, std::hypot(goals_[size_t(j)][0] - x, goals_[size_t(j)][1] - y));
      }
      if (d > best_d) best_d = d, best = {x, y, 0.02};
    }
  return best;
}

bool CubeOracle::act(double a[5]) {
  if (active_ >= 0 && skills_[size_t(active_)].done()) active_ = -1;
  if (active_ < 0) {
    const int i = choose();
    if (i >= 0) {
      active_ = i;
      skills_[size_t(i)].start(goals_[size_t(i)]);
    } else {
      for (int j = 0; j < env_.num_cubes() && active_ < 0; ++j)
        if (wanted_[size_t(j)] && !placed(j)) {
          active_ = j;
          skills_[size_t(j)].start(free_spot(j));
        }
    }
  }
  if (active_ < 0) {  // all placed: hold still with the gripper open
    const RobotState s = env_.robot_state();
    hold_still(s, -1, a);
    return false;
  }
  skills_[size_t(active_)].act(a);
  return true;
}

}  // namespace otql::manip
