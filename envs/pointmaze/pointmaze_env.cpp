#include "envs/pointmaze/pointmaze_env.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace otql::pointmaze {

PointMazeEnv::PointMazeEnv(std::string name, std::shared_ptr<const Maze> maze, MjModelPtr model, Cell start,
                           Cell goal, PointMazeOptions opt)
    : name_(std::move(name)), maze_(std::move(maze)), model_(std::move(model)), start_(start), goal_(goal),
      opt_(opt) {
  if (!maze_->free(start.i, start.j) || !maze_->free(goal.i, goal.j))
    throw std::invalid_argument(name_ + ": start and goal must be free cells");
  if (model_->nq != 2) throw std::invalid_argument(name_ + ": point-maze model must have 2 slide joints");
  data_ = make_data(model_.get());
  Maze::center(goal_, centre_x_, centre_y_);
  goal_x_ = centre_x_, goal_y_ = centre_y_;
  const float ext = float(Maze::kCellSize * std::max(maze_->height(), maze_->width()));
  obs_space_ = {2, {-ext, -ext}, {ext, ext}};
  act_space_ = {2, {-1.f, -1.f}, {1.f, 1.f}};
}

void PointMazeEnv::write_obs(float* obs) const {
  obs[0] = float(data_->qpos[0]);
  obs[1] = float(data_->qpos[1]);
}

bool PointMazeEnv::is_success(double x, double y) const {
  return std::hypot(x - goal_x_, y - goal_y_) <= opt_.goal_tolerance;
}

bool PointMazeEnv::success_from_obs(const float* obs) const {
  return std::hypot(obs[0] - centre_x_, obs[1] - centre_y_) <= opt_.goal_tolerance;
}

// Everything that decides the future of an episode: position, velocity, the solver's warm
// start (contacts are solved from it, so it changes the next steps' bits), time, goal.
std::vector<double> PointMazeEnv::get_state() const {
  return {data_->qpos[0], data_->qpos[1], data_->qvel[0], data_->qvel[1], data_->qacc_warmstart[0],
          data_->qacc_warmstart[1], data_->time, double(t_), goal_x_, goal_y_};
}

void PointMazeEnv::set_state(const std::vector<double>& s) {
  if (s.size() != 10)
    throw std::invalid_argument(name_ + ": env state has " + std::to_string(s.size()) + " values, expected 10");
  mj_resetData(model_.get(), data_.get());
  data_->qpos[0] = s[0], data_->qpos[1] = s[1], data_->qvel[0] = s[2], data_->qvel[1] = s[3];
  mj_forward(model_.get(), data_.get());
  data_->qacc_warmstart[0] = s[4], data_->qacc_warmstart[1] = s[5];
  data_->time = s[6];
  t_ = int(s[7]);
  goal_x_ = s[8], goal_y_ = s[9];
}

double PointMazeEnv::control_hz() const { return 1.0 / (opt_.physics_steps * model_->opt.timestep); }

void PointMazeEnv::reset(uint64_t seed, float* obs) {
  mj_resetData(model_.get(), data_.get());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> noise(-opt_.start_noise, opt_.start_noise);
  double x, y;
  Maze::center(start_, x, y);
  data_->qpos[0] = x + noise(rng);
  data_->qpos[1] = y + noise(rng);
  goal_x_ = centre_x_, goal_y_ = centre_y_;
  if (opt_.goal_noise > 0) {
    std::uniform_real_distribution<double> goal_noise(-opt_.goal_noise, opt_.goal_noise);
    goal_x_ += goal_noise(rng);
    goal_y_ += goal_noise(rng);
  }
  mj_forward(model_.get(), data_.get());
  t_ = 0;
  write_obs(obs);
}

void PointMazeEnv::reset_to(double x, double y) {
  mj_resetData(model_.get(), data_.get());
  data_->qpos[0] = x;
  data_->qpos[1] = y;
  mj_forward(model_.get(), data_.get());
  t_ = 0;
}

bool PointMazeEnv::physics_step(const float* action) {
  for (int k = 0; k < 2; ++k) {
    const double a = std::clamp(double(action[k]), -1.0, 1.0);
    data_->qpos[k] += opt_.action_scale * (std::isfinite(a) ? a : 0.0);
    data_->qvel[k] = 0;
  }
  data_->warning[mjWARN_BADQACC].number = 0;
  if (opt_.skip_contact_free && clear_of_walls(data_->qpos[0], data_->qpos[1])) {
    // No wall contact means no force in the plane: the floor contact sits at distance exactly
    // 0, which MuJoCo excludes (no constraint row; tested), gravity acts along z, which no
    // joint moves, and there are no actuators, springs or damping. The velocity was just
    // zeroed, so each RK4 mj_step would compute qacc = 0, store it as the solver's warm start,
    // leave qvel = 0 and qpos unchanged, and advance the time. The same, without the
    // kinematics and collision passes over every wall box (most of a step's cost).
    for (int k = 0; k < model_->nv; ++k) data_->qacc[k] = 0, data_->qacc_warmstart[k] = 0;
    for (int s = 0; s < opt_.physics_steps; ++s) data_->time += model_->opt.timestep;
    ++skipped_;
  } else {
    for (int s = 0; s < opt_.physics_steps; ++s) mj_step(model_.get(), data_.get());
  }
  return data_->warning[mjWARN_BADQACC].number == 0 && std::isfinite(data_->qpos[0]) && std::isfinite(data_->qpos[1]);
}

// True when the point's sphere is strictly apart from every wall box: MuJoCo creates a
// contact only below the geoms' margin (0 here), so none can exist. The walls are the
// cell-sized boxes of the wall cells and the radius is below half a cell, so only the 3×3
// cells around the point can be near; their footprints in the plane decide (the boxes span
// the point's height). A small slack keeps the test on the safe side of MuJoCo's rounding.
bool PointMazeEnv::clear_of_walls(double x, double y) const {
  const Cell c = maze_->cell_at(x, y);
  const double half = Maze::kCellSize / 2, reach = opt_.point_radius + 1e-6;
  for (int di = -1; di <= 1; ++di)
    for (int dj = -1; dj <= 1; ++dj) {
      const Cell n{c.i + di, c.j + dj};
      if (maze_->free(n.i, n.j)) continue;  // outside the grid counts as wall: conservative
      double cx, cy;
      Maze::center(n, cx, cy);
      const double dx = std::max(0.0, std::abs(x - cx) - half), dy = std::max(0.0, std::abs(y - cy) - half);
      if (dx * dx + dy * dy <= reach * reach) return false;
    }
  return true;
}

StepResult PointMazeEnv::step(const float* action, float* obs) {
  StepResult r;
  // "pre" timing: success of the state the action is taken in (OGBench >= 1.2.0 single-task).
  const bool success_before = is_success(data_->qpos[0], data_->qpos[1]);
  const bool stable = physics_step(action);
  ++t_;
  write_obs(obs);
  r.unstable = !stable;
  r.success = !r.unstable && success_before;
  r.reward = r.success ? 0.0 : -1.0;
  r.terminated = r.success || r.unstable;  // an unstable state ends the episode, flagged
  r.truncated = !r.terminated && t_ >= opt_.max_steps;
  return r;
}

MazeExpert::MazeExpert(std::shared_ptr<const Maze> maze) : maze_(std::move(maze)) {}

void MazeExpert::set_goal(const Cell& goal) {
  goal_ = goal;
  Maze::center(goal_, goal_x_, goal_y_);
  dist_ = maze_->bfs_distances(goal);
}

void MazeExpert::act(double x, double y, float* action) const {
  Cell c = maze_->cell_at(x, y);
  Cell target = goal_;
  const int w = maze_->width();
  if (maze_->free(c.i, c.j) && !(c == goal_)) {
    const int di[4] = {-1, 0, 1, 0}, dj[4] = {0, -1, 0, 1};  // up, left, down, right (OGBench's order)
    int best = dist_[size_t(c.i * w + c.j)];
    for (int k = 0; k < 4; ++k) {
      const int ni = c.i + di[k], nj = c.j + dj[k];
      if (!maze_->free(ni, nj)) continue;
      const int d = dist_[size_t(ni * w + nj)];
      if (d >= 0 && (best < 0 || d < best)) best = d, target = {ni, nj};
    }
  }
  double tx = goal_x_, ty = goal_y_;
  if (!(target == goal_)) Maze::center(target, tx, ty);
  // Unit-speed heading toward the target centre, as OGBench: d / (‖d‖ + 1e−6).
  const double dx = tx - x, dy = ty - y, n = std::hypot(dx, dy) + 1e-6;
  action[0] = float(dx / n);
  action[1] = float(dy / n);
}

}  // namespace otql::pointmaze
