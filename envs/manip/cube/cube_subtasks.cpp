#include "envs/manip/cube/cube_subtasks.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>

namespace otql::manip {

namespace {
constexpr double kPi = 3.14159265358979323846;
// The oracle aims well inside the success radius (0.04) so that it never stops on the edge.
constexpr double kPlaced = 0.02;
constexpr double kOccupied = 0.045;  // xy distance at which a cube blocks a target
}  // namespace

void CubeSampler::random_start(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> x(0.3, 0.55), y(-0.3, 0.3), yaw(0, 2 * kPi);
  std::vector<std::array<double, 2>> placed;
  for (int i = 0; i < env_.num_cubes(); ++i) {
    double p[3] = {0, 0, 0.02};
    for (int tries = 0; tries < 100; ++tries) {
      p[0] = x(rng), p[1] = y(rng);
      bool clear = true;
      for (const auto& q : placed) clear = clear && std::hypot(q[0] - p[0], q[1] - p[1]) > 0.07;
      if (clear) break;
    }
    placed.push_back({p[0], p[1]});
    env_.set_cube(i, p, yaw(rng));
  }
  first_ = true;
  mj_forward(env_.mj_model(), env_.data());
}

Subtask CubeSampler::sample(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1), x(0.3, 0.55), y(-0.3, 0.3);
  const int n = env_.num_cubes();
  std::vector<int> tops;
  for (int i = 0; i < n; ++i) {
    double p[3];
    env_.cube_position(i, p);
    bool covered = false;
    for (int j = 0; j < n; ++j) {
      double q[3];
      env_.cube_position(j, q);
      covered = covered || (j != i && std::hypot(q[0] - p[0], q[1] - p[1]) < 0.03 && q[2] > p[2] + 0.02);
    }
    if (!covered) tops.push_back(i);
  }
  const int cube = tops[size_t(u(rng) * double(tops.size())) % tops.size()];
  if (first_) p_stack_ = n > 1 ? 0.5 : 0.0;
  std::array<double, 3> target{x(rng), y(rng), 0.02};
  if (n > 1 && u(rng) < p_stack_) {
    for (int j : tops)
      if (j != cube) {
        double q[3];
        env_.cube_position(j, q);
        target = {q[0], q[1], q[2] + 0.04};
        break;
      }
  }
  // After the first target: U(0, 0.25) for two cubes, U(0.05, 0.35) for three
  // (generate_manipspace.py:102-105).
  if (first_ && n > 1) p_stack_ = n == 2 ? 0.25 * u(rng) : 0.05 + 0.3 * u(rng);
  first_ = false;
  Subtask s;
  s.kind = Subtask::Kind::Cube, s.index = cube, s.target = target;
  return s;
}

CubeSequencer::CubeSequencer(CubeEnv& env) : env_(env) {
  goals_.assign(size_t(env.num_cubes()), {0, 0, 0});
  wanted_.assign(size_t(env.num_cubes()), 0);
}

void CubeSequencer::set_goals(const std::vector<std::array<double, 3>>& goals) {
  goals_ = goals;
  wanted_.assign(goals_.size(), 1);
}

void CubeSequencer::set_single(int cube, const std::array<double, 3>& target) {
  wanted_.assign(goals_.size(), 0);
  wanted_[size_t(cube)] = 1;
  goals_[size_t(cube)] = target;
}

bool CubeSequencer::placed(int i) const {
  double p[3];
  env_.cube_position(i, p);
  const auto& g = goals_[size_t(i)];
  return std::hypot(p[0] - g[0], p[1] - g[1], p[2] - g[2]) < kPlaced;
}

// The first wanted, unplaced, uncovered cube whose target is free (and, if stacked, supported).
int CubeSequencer::choose() const {
  const int n = env_.num_cubes();
  for (int i = 0; i < n; ++i) {
    if (!wanted_[size_t(i)] || placed(i)) continue;
    const auto& g = goals_[size_t(i)];
    double c[3];
    env_.cube_position(i, c);
    bool blocked = false, covered = false, supported = g[2] < 0.04;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      double p[3];
      env_.cube_position(j, p);
      const double dxy = std::hypot(p[0] - g[0], p[1] - g[1]);
      if (dxy < kOccupied && std::abs(p[2] - (g[2] - 2 * kCubeHalf)) < 0.01) supported = true;
      // Taking the target's place: a cube at the target's level (cubes further below are the stack under it).
      else if (dxy < kOccupied && p[2] < g[2] + 0.01 && g[2] - p[2] < 2 * kCubeHalf - 0.005) blocked = true;
      // A cube on top of this one (a stack is taken apart from the top).
      if (std::hypot(p[0] - c[0], p[1] - c[1]) < kOccupied && p[2] > c[2] + kCubeHalf) covered = true;
    }
    if (!blocked && !covered && supported) return i;
  }
  return -1;
}

// A spot on the table far from every cube and every target (for unblocking a swap).
std::array<double, 3> CubeSequencer::free_spot(int cube) const {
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

Subtask CubeSequencer::next() const {
  Subtask s;
  const int i = choose();
  if (i >= 0) {
    s.kind = Subtask::Kind::Cube, s.index = i, s.target = goals_[size_t(i)];
    return s;
  }
  for (int j = 0; j < env_.num_cubes(); ++j)
    if (wanted_[size_t(j)] && !placed(j)) {
      s.kind = Subtask::Kind::Cube, s.index = j, s.target = free_spot(j);
      return s;
    }
  return s;
}

}  // namespace otql::manip
