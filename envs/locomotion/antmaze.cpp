#include "envs/locomotion/antmaze.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace otql::locomotion {

std::string antmaze_mjcf(const pointmaze::Maze& maze) {
  std::ostringstream walls;
  walls.precision(17);
  const double half = pointmaze::Maze::kCellSize / 2;
  for (int i = 0; i < maze.height(); ++i)
    for (int j = 0; j < maze.width(); ++j) {
      if (maze.free(i, j)) continue;
      double cx, cy;
      pointmaze::Maze::center({i, j}, cx, cy);
      walls << "    <geom name=\"block_" << i << "_" << j << "\" type=\"box\" pos=\"" << cx << " " << cy << " 1\" size=\""
            << half << " " << half << " 1\" contype=\"1\" conaffinity=\"1\" rgba=\"0.7 0.5 0.3 1\"/>\n";
    }
  Floor f;
  f.x = 2.0 * (maze.width() - 3), f.y = 2.0 * (maze.height() - 3);
  f.half_x = 2.0 * maze.width(), f.half_y = 2.0 * maze.height();
  return ant_mjcf(f, walls.str());
}

AntMazeEnv::AntMazeEnv(std::string name, std::shared_ptr<const pointmaze::Maze> maze, MjModelPtr model,
                       pointmaze::Cell start, pointmaze::Cell goal)
    : name_(std::move(name)), maze_(std::move(maze)), model_(std::move(model)), data_(make_data(model_.get())),
      start_(start), goal_(goal) {
  if (model_->nq != kAntQpos || model_->nv != kAntQvel || model_->nu != kAntAct)
    throw std::logic_error(name_ + ": unexpected model sizes");
  pointmaze::Maze::center(goal_, goal_x_, goal_y_);
  obs_space_.dim = kAntQpos + kAntQvel;
  obs_space_.low.assign(size_t(obs_space_.dim), -INFINITY);
  obs_space_.high.assign(size_t(obs_space_.dim), INFINITY);
  act_space_.dim = kAntAct;
  act_space_.low.assign(kAntAct, -1.f);
  act_space_.high.assign(kAntAct, 1.f);
}

void AntMazeEnv::reset_at(std::mt19937_64& rng, double x, double y) {
  auto* d = data_.get();
  ant_reset(model_.get(), d, rng);
  d->qpos[0] = x;
  d->qpos[1] = y;
  mj_forward(model_.get(), d);
  t_ = 0;
}

bool AntMazeEnv::physics_step(const float* action) { return ant_physics_step(model_.get(), data_.get(), action); }

void AntMazeEnv::reset(uint64_t seed, float* obs) {
  std::mt19937_64 rng(seed);
  double x, y;
  pointmaze::Maze::center(start_, x, y);
  std::uniform_real_distribution<double> u(-kStartNoise, kStartNoise);
  // The ant's reset noise is drawn first, then the start's (maze.py: reset, then set_xy).
  std::mt19937_64 ant_rng(rng());
  const double nx = u(rng), ny = u(rng);
  reset_at(ant_rng, x + nx, y + ny);
  write_obs(obs);
}

void AntMazeEnv::write_obs(float* obs) const {
  const auto* d = data_.get();
  for (int k = 0; k < kAntQpos; ++k) obs[k] = float(d->qpos[k]);
  for (int k = 0; k < kAntQvel; ++k) obs[kAntQpos + k] = float(d->qvel[k]);
}

bool AntMazeEnv::success_from_obs(const float* obs) const {
  return std::hypot(double(obs[0]) - goal_x_, double(obs[1]) - goal_y_) <= kGoalTolerance;
}

StepResult AntMazeEnv::step(const float* action, float* obs) {
  auto* d = data_.get();
  const bool success_before = std::hypot(d->qpos[0] - goal_x_, d->qpos[1] - goal_y_) <= kGoalTolerance;
  const bool stable = ant_physics_step(model_.get(), d, action);
  ++t_;
  write_obs(obs);
  StepResult r;
  r.unstable = !stable;
  r.success = stable && success_before;
  r.reward = r.success ? 0.0 : -1.0;
  r.terminated = r.success || r.unstable;
  r.truncated = !r.terminated && t_ >= max_episode_steps();
  return r;
}

std::vector<double> AntMazeEnv::get_state() const {
  const auto* d = data_.get();
  std::vector<double> s(d->qpos, d->qpos + kAntQpos);
  s.insert(s.end(), d->qvel, d->qvel + kAntQvel);
  s.insert(s.end(), d->qacc_warmstart, d->qacc_warmstart + kAntQvel);
  s.push_back(d->time);
  s.push_back(double(t_));
  return s;
}

void AntMazeEnv::set_state(const std::vector<double>& s) {
  constexpr size_t kSize = kAntQpos + 2 * kAntQvel + 2;
  if (s.size() != kSize)
    throw std::invalid_argument(name_ + ": set_state: " + std::to_string(kSize) + " values expected, got " +
                                std::to_string(s.size()));
  auto* d = data_.get();
  std::copy(s.begin(), s.begin() + kAntQpos, d->qpos);
  std::copy(s.begin() + kAntQpos, s.begin() + kAntQpos + kAntQvel, d->qvel);
  d->time = s[kAntQpos + 2 * kAntQvel];
  t_ = int(s[kAntQpos + 2 * kAntQvel + 1]);
  mj_forward(model_.get(), d);
  std::copy(s.begin() + kAntQpos + kAntQvel, s.begin() + kAntQpos + 2 * kAntQvel, d->qacc_warmstart);
}

}  // namespace otql::locomotion
