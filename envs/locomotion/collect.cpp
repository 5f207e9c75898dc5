#include "envs/locomotion/collect.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "envs/locomotion/locomaze.h"
#include "envs/mujoco_model.h"
#include "envs/pointmaze/collect.h"
#include "envs/registry.h"

namespace otql::locomotion {

TransitionData collect_ant_navigate(const std::string& task, const AntNavigateOptions& opt, const LowLevelPolicy& policy) {
  auto env = make_task(task);
  auto* am = dynamic_cast<LocoMazeEnv*>(env.get());
  if (!am || am->walker() != Walker::Ant) throw std::invalid_argument(task + ": ant navigate collection needs an antmaze task");
  const auto maze = std::shared_ptr<const pointmaze::Maze>(&am->maze(), [](const pointmaze::Maze*) {});
  const auto starts = maze->free_cells();
  pointmaze::NavigateGoals goal(maze);
  std::mt19937_64 rng(opt.seed);
  std::uniform_int_distribution<size_t> pick_start(0, starts.size() - 1);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, opt.noise);
  TransitionData d;
  d.n = int64_t(opt.episodes) * opt.episode_steps;
  d.obs_dim = kAntQpos + kAntQvel, d.act_dim = kAntAct, d.nq = kAntQpos, d.nv = kAntQvel;
  d.task = task;
  d.generator = "otql ant navigate: BFS oracle + low-level policy, noise " + std::to_string(opt.noise);
  d.seed = int64_t(opt.seed);
  d.observations.reserve(size_t(d.n * d.obs_dim)), d.next_observations.reserve(size_t(d.n * d.obs_dim));
  d.actions.reserve(size_t(d.n * d.act_dim)), d.qpos.reserve(size_t(d.n * d.nq)), d.qvel.reserve(size_t(d.n * d.nv));
  d.timeouts.assign(size_t(d.n), 0);
  d.episode_ends.assign(size_t(d.n), 0);
  const auto* data = static_cast<const mjData*>(am->data());
  std::vector<float> obs(size_t(d.obs_dim)), next(size_t(d.obs_dim)), in(size_t(d.obs_dim)), act(kAntAct);
  for (int ep = 0; ep < opt.episodes; ++ep) {
    double x, y;
    pointmaze::Maze::center(starts[pick_start(rng)], x, y);
    x += jitter(rng), y += jitter(rng);
    std::mt19937_64 ant_rng(rng());
    am->reset_at(ant_rng, x, y);
    goal.draw(rng);
    am->observe(obs.data());
    for (int t = 0; t < opt.episode_steps; ++t) {
      float dir[2];
      goal.oracle().act(data->qpos[0], data->qpos[1], dir);  // d / (‖d‖ + 1e−6) toward the subgoal
      std::copy(obs.begin() + 2, obs.end(), in.begin());
      in[size_t(d.obs_dim - 2)] = dir[0], in[size_t(d.obs_dim - 1)] = dir[1];
      policy(in.data(), act.data());
      for (float& a : act) a = float(std::clamp(double(a) + noise(rng), -1.0, 1.0));
      d.observations.insert(d.observations.end(), obs.begin(), obs.end());
      d.qpos.insert(d.qpos.end(), data->qpos, data->qpos + kAntQpos);
      d.qvel.insert(d.qvel.end(), data->qvel, data->qvel + kAntQvel);
      d.actions.insert(d.actions.end(), act.begin(), act.end());
      if (!am->physics_step(act.data()))
        throw std::runtime_error(task + ": the simulation became unstable in episode " + std::to_string(ep));
      am->observe(next.data());
      d.next_observations.insert(d.next_observations.end(), next.begin(), next.end());
      if (std::hypot(data->qpos[0] - goal.x(), data->qpos[1] - goal.y()) <= opt.goal_tolerance) goal.draw(rng);
      obs.swap(next);
    }
    const size_t last = size_t(int64_t(ep + 1) * opt.episode_steps - 1);
    d.timeouts[last] = d.episode_ends[last] = 1;
  }
  return d;
}

OracleResult oracle_success(const std::string& task, int episodes, uint64_t seed, double noise,
                            const LowLevelPolicy& policy) {
  auto env = make_task(task);
  auto* am = dynamic_cast<LocoMazeEnv*>(env.get());
  if (!am || am->walker() != Walker::Ant) throw std::invalid_argument(task + ": the oracle's success needs an antmaze task");
  pointmaze::MazeExpert oracle(std::shared_ptr<const pointmaze::Maze>(&am->maze(), [](const pointmaze::Maze*) {}));
  oracle.set_goal(am->goal_cell());
  const int obs_dim = env->observation_space().dim, act_dim = env->action_space().dim;
  std::vector<float> obs(static_cast<size_t>(obs_dim)), in(static_cast<size_t>(obs_dim)), act(static_cast<size_t>(act_dim));
  std::mt19937_64 rng(seed ^ 0x6f7261636c65ull);
  std::normal_distribution<double> gauss(0.0, 1.0);
  OracleResult r;
  r.episodes = episodes;
  double steps = 0;
  for (int ep = 0; ep < episodes; ++ep) {
    env->reset(seed + uint64_t(ep), obs.data());
    for (int t = 0; t < env->max_episode_steps(); ++t) {
      float dir[2];
      oracle.act(double(obs[0]), double(obs[1]), dir);
      std::copy(obs.begin() + 2, obs.end(), in.begin());
      in[size_t(obs_dim - 2)] = dir[0], in[size_t(obs_dim - 1)] = dir[1];
      policy(in.data(), act.data());
      if (noise > 0)
        for (float& a : act) a = float(std::clamp(double(a) + noise * gauss(rng), -1.0, 1.0));
      const StepResult s = env->step(act.data(), obs.data());
      if (s.unstable) {
        ++r.unstable;
        break;
      }
      if (s.success) {
        ++r.successes, steps += t + 1;
        break;
      }
      if (s.terminated || s.truncated) break;
    }
  }
  r.mean_success_steps = r.successes > 0 ? steps / r.successes : 0;
  return r;
}

double subgoal_reach_rate(int trials, uint64_t seed, double distance, int max_steps, const LowLevelPolicy& policy) {
  const MjModelPtr& model = ant_model();
  const mjModel* m = model.get();
  MjDataPtr data = make_data(m);
  mjData* d = data.get();
  std::vector<float> in(size_t(kAntQpos + kAntQvel)), act(kAntAct);
  int reached = 0;
  for (int k = 0; k < trials; ++k) {
    std::mt19937_64 rng(seed + uint64_t(k));
    ant_reset(m, d, rng);
    const double angle = std::uniform_real_distribution<double>(0.0, 2 * M_PI)(rng);
    const double gx = d->qpos[0] + distance * std::cos(angle), gy = d->qpos[1] + distance * std::sin(angle);
    for (int t = 0; t < max_steps; ++t) {
      const double dx = gx - d->qpos[0], dy = gy - d->qpos[1], n = std::hypot(dx, dy) + 1e-6;
      for (int i = 2; i < kAntQpos; ++i) in[size_t(i - 2)] = float(d->qpos[i]);
      for (int i = 0; i < kAntQvel; ++i) in[size_t(kAntQpos - 2 + i)] = float(d->qvel[i]);
      in[size_t(kAntQpos + kAntQvel - 2)] = float(dx / n), in[size_t(kAntQpos + kAntQvel - 1)] = float(dy / n);
      policy(in.data(), act.data());
      if (!ant_physics_step(m, d, act.data())) break;
      if (std::hypot(gx - d->qpos[0], gy - d->qpos[1]) <= 0.5) {
        ++reached;
        break;
      }
    }
  }
  return trials > 0 ? double(reached) / trials : 0.0;
}

}  // namespace otql::locomotion
