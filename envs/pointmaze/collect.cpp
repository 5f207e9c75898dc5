#include "envs/pointmaze/collect.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "envs/pointmaze/pointmaze_env.h"
#include "envs/registry.h"

namespace otql::pointmaze {

NavigateGoals::NavigateGoals(std::shared_ptr<const Maze> maze) : goals_(maze->vertex_cells()), oracle_(maze) {}

void NavigateGoals::draw(std::mt19937_64& rng) {
  std::uniform_int_distribution<size_t> pick(0, goals_.size() - 1);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  const Cell g = goals_[pick(rng)];
  oracle_.set_goal(g);
  Maze::center(g, gx_, gy_);
  gx_ += jitter(rng), gy_ += jitter(rng);
}

TransitionData collect_navigate(const std::string& task, const NavigateOptions& opt) {
  auto env = make_task(task);
  auto* pm = dynamic_cast<PointMazeEnv*>(env.get());
  if (!pm) throw std::invalid_argument(task + ": navigate collection needs a point-maze task");
  const auto maze = std::shared_ptr<const Maze>(&pm->maze(), [](const Maze*) {});  // owned by the env
  const auto starts = maze->free_cells();  // OGBench: episodes start in any free cell...
  NavigateGoals goal(maze);  // ...and walk to vertex cells (no corridor pieces)
  std::mt19937_64 rng(opt.seed);
  std::uniform_int_distribution<size_t> pick_start(0, starts.size() - 1);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, opt.noise);
  // The data env is the goal-conditioned one: every goal gets ±1 noise per axis, and the
  // oracle (which heads for the goal cell's centre) is given a new goal when the state after
  // a step is within 1.0 of the noisy goal ("post" timing, at most one new goal per step).

  TransitionData d;
  d.n = int64_t(opt.episodes) * opt.episode_steps;
  d.obs_dim = 2, d.act_dim = 2, d.nq = 2, d.nv = 2;
  d.task = task;
  d.generator = "otql navigate BFS expert, noise " + std::to_string(opt.noise);
  d.seed = int64_t(opt.seed);
  for (auto* v : {&d.observations, &d.actions, &d.next_observations, &d.qpos, &d.qvel}) v->reserve(size_t(d.n) * 2);
  // No rewards/terminals: the data serve every task of the maze, relabelled at load time.
  d.timeouts.assign(size_t(d.n), 0);
  d.episode_ends.assign(size_t(d.n), 0);

  const mjData* data = pm->data();
  for (int ep = 0; ep < opt.episodes; ++ep) {
    double x, y;
    Maze::center(starts[pick_start(rng)], x, y);
    pm->reset_to(x + jitter(rng), y + jitter(rng));
    goal.draw(rng);
    for (int t = 0; t < opt.episode_steps; ++t) {
      const double px = data->qpos[0], py = data->qpos[1];
      float a[2];
      goal.oracle().act(px, py, a);
      for (float& ak : a) ak = float(std::clamp(double(ak) + noise(rng), -1.0, 1.0));
      d.observations.insert(d.observations.end(), {float(px), float(py)});
      d.qpos.insert(d.qpos.end(), {float(px), float(py)});
      d.qvel.insert(d.qvel.end(), {float(data->qvel[0]), float(data->qvel[1])});
      d.actions.insert(d.actions.end(), {a[0], a[1]});
      if (!pm->physics_step(a)) throw std::runtime_error(task + ": simulation became unstable during collection");
      const double nx = data->qpos[0], ny = data->qpos[1];
      d.next_observations.insert(d.next_observations.end(), {float(nx), float(ny)});
      if (std::hypot(nx - goal.x(), ny - goal.y()) <= opt.goal_tolerance) goal.draw(rng);  // arrived: the next goal
    }
    const size_t last = size_t(int64_t(ep + 1) * opt.episode_steps - 1);
    d.timeouts[last] = d.episode_ends[last] = 1;  // episodes end only on the time limit
  }
  return d;
}

}  // namespace otql::pointmaze
