#include "envs/manip/collect.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

#include "envs/manip/cube/cube_oracle.h"
#include "envs/manip/puzzle/puzzle_oracle.h"
#include "envs/registry.h"

namespace otql::manip {

namespace {

constexpr double kPi = 3.14159265358979323846;

// What data collection needs from a family's expert.
class Expert {
 public:
  virtual ~Expert() = default;
  virtual double default_random_prob() const = 0;
  virtual int subtask_cap() const = 0;                  // steps before a subtask is abandoned
  virtual void random_start(std::mt19937_64& rng) = 0;  // objects of a play episode
  virtual void new_subtask(std::mt19937_64& rng) = 0;
  virtual void solve_task() = 0;                         // demos: the task's own goal
  virtual bool act(double a[5]) = 0;                     // false when the subtask is done
};

class CubeExpert : public Expert {
 public:
  explicit CubeExpert(CubeEnv& env) : env_(env), oracle_(env) {}
  double default_random_prob() const override { return 0.1; }
  int subtask_cap() const override { return 200; }
  // OGBench: cubes ~ U([0.3, 0.55] × [−0.3, 0.3]) apart from each other, yaw U(0, 2π).
  void random_start(std::mt19937_64& rng) override {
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
  // A random top cube to a random spot, or (p_stack) onto another top cube: OGBench uses
  // p_stack 0.5 for an episode's first target, then U(0, 0.25) for cube-double, 0 for single.
  void new_subtask(std::mt19937_64& rng) override {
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
    if (first_ && n > 1) p_stack_ = 0.25 * u(rng);
    first_ = false;
    oracle_.set_subtask(cube, target);
  }
  void solve_task() override { oracle_.set_goals(env_.task().goal); }
  bool act(double a[5]) override { return oracle_.act(a); }

 private:
  CubeEnv& env_;
  CubeOracle oracle_;
  bool first_ = true;
  double p_stack_ = 0;
};

class PuzzleExpert : public Expert {
 public:
  explicit PuzzleExpert(PuzzleEnv& env) : env_(env), oracle_(env) {}
  double default_random_prob() const override { return 0.2; }
  int subtask_cap() const override { return 100; }
  void random_start(std::mt19937_64& rng) override {
    Board b{};
    for (auto& v : b) v = uint8_t(rng() & 1);
    env_.set_board(b);
    mj_forward(env_.mj_model(), env_.data());
  }
  void new_subtask(std::mt19937_64& rng) override { oracle_.set_press(int(rng() % kButtons)); }
  void solve_task() override { oracle_.set_goal(env_.task().goal); }
  bool act(double a[5]) override { return oracle_.act(a); }

 private:
  PuzzleEnv& env_;
  PuzzleOracle oracle_;
};

std::unique_ptr<Expert> make_expert(ManipEnv& env) {
  if (auto* c = dynamic_cast<CubeEnv*>(&env)) return std::make_unique<CubeExpert>(*c);
  if (auto* p = dynamic_cast<PuzzleEnv*>(&env)) return std::make_unique<PuzzleExpert>(*p);
  throw std::invalid_argument(env.name() + ": this task family has no scripted expert");
}

ManipEnv& manip_env(std::unique_ptr<Env>& env, const std::string& task) {
  auto* m = dynamic_cast<ManipEnv*>(env.get());
  if (!m) throw std::invalid_argument(task + ": not a manipulation task");
  return *m;
}

TransitionData empty_data(ManipEnv& env, const std::string& generator, uint64_t seed) {
  TransitionData d;
  d.obs_dim = env.observation_space().dim;
  d.act_dim = env.action_space().dim;
  d.nq = env.mj_model()->nq, d.nv = env.mj_model()->nv;
  d.task = env.name();
  d.generator = generator;
  d.seed = int64_t(seed);
  return d;
}

// Noise on the expert's 5-D action, then the action as the env applies it (clipped; 4-D tasks
// drop Δyaw).
void noisy_action(const double expert[5], double xi, double random_prob, std::mt19937_64& rng, ManipEnv& env,
                  float* out) {
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(0, 1), r(-1, 1);
  double a[5];
  const double scale[5] = {1, 1, 1, 3, 10};
  const bool random = u(rng) < random_prob;
  for (int k = 0; k < 5; ++k) a[k] = std::clamp(random ? r(rng) : expert[k] + xi * scale[k] * g(rng), -1.0, 1.0);
  if (env.action_space().dim == 5) {
    for (int k = 0; k < 5; ++k) out[k] = float(a[k]);
  } else {
    out[0] = float(a[0]), out[1] = float(a[1]), out[2] = float(a[2]), out[3] = float(a[4]);
  }
}

// Appends the pre-step state of `env` (qpos, qvel) to `d`.
void record_state(ManipEnv& env, TransitionData& d) {
  const mjData* s = env.mj_data();
  for (int k = 0; k < d.nq; ++k) d.qpos.push_back(float(s->qpos[k]));
  for (int k = 0; k < d.nv; ++k) d.qvel.push_back(float(s->qvel[k]));
}

}  // namespace

TransitionData collect_play(const std::string& task, const PlayOptions& opt) {
  auto owned = make_task(task);
  ManipEnv& env = manip_env(owned, task);
  auto expert = make_expert(env);
  const double prand = opt.random_action_prob >= 0 ? opt.random_action_prob : expert->default_random_prob();
  TransitionData d = empty_data(env, "otql play: noisy scripted expert on random subtasks, xi ~ U(0, " +
                                         std::to_string(opt.max_noise) + "), random actions p " + std::to_string(prand),
                                opt.seed);
  const int64_t n = int64_t(opt.episodes) * opt.episode_steps;
  d.observations.reserve(size_t(n * d.obs_dim));
  d.next_observations.reserve(size_t(n * d.obs_dim));
  d.actions.reserve(size_t(n * d.act_dim));
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<float> obs(size_t(d.obs_dim)), next(size_t(d.obs_dim)), act(size_t(d.act_dim));
  for (int ep = 0; ep < opt.episodes; ++ep) {
    env.reset_dynamics(rng);
    expert->random_start(rng);
    env.observe(obs.data());
    const double xi = opt.max_noise * u(rng);
    expert->new_subtask(rng);
    int sub_steps = 0;
    for (int t = 0; t < opt.episode_steps; ++t) {
      double a[5];
      if (!expert->act(a) || ++sub_steps > expert->subtask_cap()) {
        expert->new_subtask(rng);
        sub_steps = 0;
        expert->act(a);
      }
      noisy_action(a, xi, prand, rng, env, act.data());
      record_state(env, d);
      d.observations.insert(d.observations.end(), obs.begin(), obs.end());
      d.actions.insert(d.actions.end(), act.begin(), act.end());
      env.step(act.data(), next.data());  // rewards are relabelled at load; the episode runs on
      if (env.last_step_out_of_bounds())
        throw std::runtime_error(task + ": an object left the workspace during collection (episode " +
                                 std::to_string(ep) + ", step " + std::to_string(t) + ")");
      d.next_observations.insert(d.next_observations.end(), next.begin(), next.end());
      obs.swap(next);
    }
    d.n += opt.episode_steps;
    d.rewards.resize(size_t(d.n), 0.f);
    d.terminals.resize(size_t(d.n), 0);
    d.timeouts.resize(size_t(d.n), 0);
    d.timeouts.back() = 1;
  }
  return d;
}

TransitionData collect_demos(const std::string& task, const DemoOptions& opt) {
  auto owned = make_task(task);
  ManipEnv& env = manip_env(owned, task);
  auto expert = make_expert(env);
  TransitionData d = empty_data(env, "otql demos: scripted expert on the task, xi " + std::to_string(opt.noise), opt.seed);
  std::mt19937_64 rng(opt.seed);
  std::vector<float> obs(size_t(d.obs_dim)), next(size_t(d.obs_dim)), act(size_t(d.act_dim));
  const int attempts = opt.max_attempts > 0 ? opt.max_attempts : 10 * opt.episodes;
  int kept = 0;
  for (int attempt = 0; attempt < attempts && kept < opt.episodes; ++attempt) {
    TransitionData ep = empty_data(env, "", 0);
    env.reset(rng(), obs.data());
    expert->solve_task();
    StepResult r;
    for (int t = 0; t < env.max_episode_steps(); ++t) {
      double a[5];
      expert->act(a);
      noisy_action(a, opt.noise, 0.0, rng, env, act.data());
      record_state(env, ep);
      ep.observations.insert(ep.observations.end(), obs.begin(), obs.end());
      ep.actions.insert(ep.actions.end(), act.begin(), act.end());
      r = env.step(act.data(), next.data());
      ep.next_observations.insert(ep.next_observations.end(), next.begin(), next.end());
      ep.rewards.push_back(float(r.reward));
      ep.terminals.push_back(r.terminated);
      ep.timeouts.push_back(r.truncated);
      ++ep.n;
      obs.swap(next);
      if (r.terminated || r.truncated) break;
    }
    if (!r.success) continue;
    ++kept;
    d.n += ep.n;
    for (auto [dst, src] : {std::pair{&d.observations, &ep.observations}, {&d.actions, &ep.actions},
                            {&d.next_observations, &ep.next_observations}, {&d.rewards, &ep.rewards},
                            {&d.qpos, &ep.qpos}, {&d.qvel, &ep.qvel}})
      dst->insert(dst->end(), src->begin(), src->end());
    d.terminals.insert(d.terminals.end(), ep.terminals.begin(), ep.terminals.end());
    d.timeouts.insert(d.timeouts.end(), ep.timeouts.begin(), ep.timeouts.end());
  }
  if (kept < opt.episodes)
    throw std::runtime_error(task + ": only " + std::to_string(kept) + " of " + std::to_string(opt.episodes) +
                             " demonstrations succeeded in " + std::to_string(attempts) + " attempts");
  return d;
}

}  // namespace otql::manip
