#include "envs/locomotion/locomaze.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace otql::locomotion {

std::string locomaze_mjcf(const pointmaze::Maze& maze, Walker walker) {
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
  if (walker == Walker::Ant) return ant_mjcf(f, walls.str());
  return humanoid_mjcf(f, walls.str());
}

LocoMazeEnv::LocoMazeEnv(std::string name, Walker walker, std::shared_ptr<const pointmaze::Maze> maze,
                         MjModelPtr model, pointmaze::Cell start, pointmaze::Cell goal)
    : name_(std::move(name)), walker_(walker), maze_(std::move(maze)), model_(std::move(model)),
      data_(make_data(model_.get())), start_(start), goal_(goal) {
  const bool ant = walker_ == Walker::Ant;
  if (model_->nq != (ant ? kAntQpos : kHumanoidQpos) || model_->nu != (ant ? kAntAct : kHumanoidAct))
    throw std::logic_error(name_ + ": unexpected model sizes");
  pointmaze::Maze::center(goal_, goal_x_, goal_y_);
  obs_space_.dim = ant ? kAntQpos + kAntQvel : kHumanoidObs;
  obs_space_.low.assign(size_t(obs_space_.dim), -INFINITY);
  obs_space_.high.assign(size_t(obs_space_.dim), INFINITY);
  act_space_.dim = ant ? kAntAct : kHumanoidAct;
  act_space_.low.assign(size_t(act_space_.dim), -1.f);
  act_space_.high.assign(size_t(act_space_.dim), 1.f);
}

void LocoMazeEnv::reset_at(std::mt19937_64& rng, double x, double y) {
  auto* d = data_.get();
  if (walker_ == Walker::Ant) ant_reset(model_.get(), d, rng);
  else humanoid_reset(model_.get(), d, rng);
  d->qpos[0] = x;
  d->qpos[1] = y;
  mj_forward(model_.get(), d);
  t_ = 0;
}

bool LocoMazeEnv::physics_step(const float* action) {
  return walker_ == Walker::Ant ? ant_physics_step(model_.get(), data_.get(), action)
                                : humanoid_physics_step(model_.get(), data_.get(), action);
}

void LocoMazeEnv::reset(uint64_t seed, float* obs) {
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

void LocoMazeEnv::write_obs(float* obs) const {
  const auto* d = data_.get();
  if (walker_ == Walker::Humanoid) return humanoid_observe(model_.get(), d, obs);
  for (int k = 0; k < kAntQpos; ++k) obs[k] = float(d->qpos[k]);
  for (int k = 0; k < kAntQvel; ++k) obs[kAntQpos + k] = float(d->qvel[k]);
}

bool LocoMazeEnv::success_from_obs(const float* obs) const {
  return std::hypot(double(obs[0]) - goal_x_, double(obs[1]) - goal_y_) <= kGoalTolerance;
}

StepResult LocoMazeEnv::step(const float* action, float* obs) {
  auto* d = data_.get();
  const bool success_before = std::hypot(d->qpos[0] - goal_x_, d->qpos[1] - goal_y_) <= kGoalTolerance;
  const bool stable = physics_step(action);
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

std::vector<double> LocoMazeEnv::get_state() const {
  const auto* d = data_.get();
  const int nq = model_->nq, nv = model_->nv;
  std::vector<double> s(d->qpos, d->qpos + nq);
  s.insert(s.end(), d->qvel, d->qvel + nv);
  s.insert(s.end(), d->qacc_warmstart, d->qacc_warmstart + nv);
  s.push_back(d->time);
  s.push_back(double(t_));
  return s;
}

void LocoMazeEnv::set_state(const std::vector<double>& s) {
  const long nq = model_->nq, nv = model_->nv;
  const size_t size = size_t(nq + 2 * nv + 2);
  if (s.size() != size)
    throw std::invalid_argument(name_ + ": set_state: " + std::to_string(size) + " values expected, got " +
                                std::to_string(s.size()));
  auto* d = data_.get();
  std::copy(s.begin(), s.begin() + nq, d->qpos);
  std::copy(s.begin() + nq, s.begin() + nq + nv, d->qvel);
  d->time = s[size_t(nq + 2 * nv)];
  t_ = int(s[size_t(nq + 2 * nv + 1)]);
  mj_forward(model_.get(), d);
  std::copy(s.begin() + nq + nv, s.begin() + nq + 2 * nv, d->qacc_warmstart);
}

}  // namespace otql::locomotion
