#include "envs/manip/collect.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <stdexcept>

#include "envs/manip/family.h"
#include "envs/manip/plan_expert.h"
#include "envs/registry.h"

namespace otql::manip {

namespace {

ManipEnv& manip_env(std::unique_ptr<Env>& env, const std::string& task) {
  auto* m = dynamic_cast<ManipEnv*>(env.get());
  if (!m) throw std::invalid_argument(task + ": not a manipulation task");
  return *m;
}

TransitionData empty_data(ManipEnv& env, const std::string& generator, uint64_t seed) {
  TransitionData d;
  d.instruction = env.instruction();
  if (env.image_size() > 0) {
    d.image_size = env.image_size();
    d.cameras = env.cameras();
    d.images.resize(d.cameras.size());
    d.next_images.resize(d.cameras.size());
  }
  d.obs_dim = env.observation_space().dim;
  d.act_dim = env.action_space().dim;
  d.nq = env.mj_model()->nq, d.nv = env.mj_model()->nv;
  d.task = env.name();
  d.generator = generator;
  d.seed = int64_t(seed);
  return d;
}

// Noise on the expert's 5-D action, then the action as the env applies it (clipped; 4-D tasks
// drop Δyaw). True when the action is a uniformly random one.
bool noisy_action(const double expert[5], double xi, double random_prob, std::mt19937_64& rng, ManipEnv& env,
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
  return random;
}

// Appends a 5-D action as the env applies it (clipped; 4-D tasks drop Δyaw).
void append_action(const double a[5], const ManipEnv& env, std::vector<float>& out) {
  for (int k = 0; k < 5; ++k)
    if (env.action_space().dim == 5 || k != 3) out.push_back(float(std::clamp(a[k], -1.0, 1.0)));
}

// Appends the env's current frames to `frames` (one vector per camera).
void record_images(const ManipEnv& env, std::vector<std::vector<uint8_t>>& frames) {
  const size_t bytes = size_t(env.image_size()) * size_t(env.image_size()) * 3;
  for (size_t c = 0; c < frames.size(); ++c)
    frames[c].insert(frames[c].end(), env.image(int(c)), env.image(int(c)) + bytes);
}

void enable_pixels(ManipEnv& env, const PixelOptions& p) {
  if (p.size > 0) env.enable_pixels(p.size, p.cameras);
}

// Appends the pre-step state of `env` (qpos, qvel) to `d`.
void record_state(ManipEnv& env, TransitionData& d) {
  const mjData* s = env.mj_data();
  for (int k = 0; k < d.nq; ++k) d.qpos.push_back(float(s->qpos[k]));
  for (int k = 0; k < d.nv; ++k) d.qvel.push_back(float(s->qvel[k]));
}

// One data step of a family dataset: the pre-step state, frames and observation, the action, the
// step (rewards are relabelled at load; the episode runs on), the successor's frames and
// observation; `obs` becomes the successor. True if an object left the workspace.
bool step_and_record(ManipEnv& env, TransitionData& d, const std::vector<float>& act, std::vector<float>& obs,
                     std::vector<float>& next) {
  record_state(env, d);
  record_images(env, d.images);
  d.observations.insert(d.observations.end(), obs.begin(), obs.end());
  d.actions.insert(d.actions.end(), act.begin(), act.end());
  env.step(act.data(), next.data());
  record_images(env, d.next_images);
  d.next_observations.insert(d.next_observations.end(), next.begin(), next.end());
  obs.swap(next);
  return env.last_step_out_of_bounds();
}

// Room for n transitions of a family dataset (states and actions; frames grow as recorded).
void reserve_rows(TransitionData& d, int64_t n) {
  d.observations.reserve(size_t(n * d.obs_dim));
  d.next_observations.reserve(size_t(n * d.obs_dim));
  d.actions.reserve(size_t(n * d.act_dim));
}

}  // namespace

TransitionData collect_noisy(const std::string& task, const NoisyOptions& opt) {
  auto owned = make_task(task);
  ManipEnv& env = manip_env(owned, task);
  enable_pixels(env, opt.pixels);
  auto expert = make_expert(env);
  const double prand = opt.random_action_prob >= 0 ? opt.random_action_prob : expert->default_random_prob();
  TransitionData d = empty_data(env, "otql noisy: closed-loop (markov) expert on random subtasks, xi ~ U(0, " +
                                         std::to_string(opt.max_noise) + "), random actions p " + std::to_string(prand),
                                opt.seed);
  d.instruction.clear();  // noisy data serve every task of the family: no one task's instruction
  reserve_rows(d, int64_t(opt.episodes) * opt.episode_steps);
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<float> obs(size_t(d.obs_dim)), next(size_t(d.obs_dim)), act(size_t(d.act_dim));
  for (int ep = 0; ep < opt.episodes; ++ep) {
    env.reset_dynamics(rng);
    expert->random_start(rng);
    env.observe(obs.data());
    env.render_images();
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
      const bool random = noisy_action(a, xi, prand, rng, env, act.data());
      if (opt.noiseless_actions) append_action(a, env, *opt.noiseless_actions);
      if (opt.random_actions) opt.random_actions->push_back(uint8_t(random));
      if (step_and_record(env, d, act, obs, next))
        throw std::runtime_error(task + ": an object left the workspace during collection (episode " +
                                 std::to_string(ep) + ", step " + std::to_string(t) + ")");
    }
    d.n += opt.episode_steps;  // no rewards/terminals: relabelled per task at load time
    d.timeouts.resize(size_t(d.n), 0);
    d.episode_ends.resize(size_t(d.n), 0);
    d.timeouts.back() = d.episode_ends.back() = 1;
  }
  return d;
}

// OGBench generate_manipspace.py:94-176 with the plan oracle: the stored action is the oracle's
// (already clipped, no noise or random actions on top); after a step whose action used the
// plan's last sample, a new target is set and planned from the new state.
TransitionData collect_play(const std::string& task, const PlayOptions& opt) {
  auto owned = make_task(task);
  ManipEnv& env = manip_env(owned, task);
  enable_pixels(env, opt.pixels);
  auto expert = make_expert(env, Oracle::Plan, opt.noise);
  const auto* plan_expert = dynamic_cast<const PlanExpert*>(expert.get());
  TransitionData d = empty_data(env, "", opt.seed);
  d.instruction.clear();  // play data serve every task of the family: no one task's instruction
  reserve_rows(d, int64_t(opt.episodes) * opt.episode_steps);
  std::mt19937_64 rng(opt.seed);
  std::vector<float> obs(size_t(d.obs_dim)), next(size_t(d.obs_dim)), act(size_t(d.act_dim));
  int redone = 0;
  for (int ep = 0; ep < opt.episodes; ++ep) {
    // Where this episode's rows start, to drop them if it is redone.
    const size_t n_obs = d.observations.size(), n_act = d.actions.size(), n_qpos = d.qpos.size(), n_qvel = d.qvel.size();
    const size_t n_clean = opt.noiseless_actions ? opt.noiseless_actions->size() : 0;
    std::vector<size_t> n_img;
    for (const auto& f : d.images) n_img.push_back(f.size());
    for (int attempt = 0;; ++attempt) {
      if (attempt > 100) throw std::runtime_error(task + ": episode " + std::to_string(ep) + " redone 100 times");
      env.reset_dynamics(rng);
      expert->random_start(rng);
      env.observe(obs.data());
      env.render_images();
      expert->new_subtask(rng);  // the reset's first target (cube_env.py:589, p_stack 0.5)
      bool healthy = true;
      for (int t = 0; t < opt.episode_steps && healthy; ++t) {
        double a[5];
        const bool more = expert->act(a);
        healthy = expert->healthy();  // checked on the stored (pre-step) states, as OGBench's qpos rows
        for (int k = 0; k < d.act_dim; ++k) act[size_t(k)] = float(a[d.act_dim == 5 ? k : (k == 3 ? 4 : k)]);
        if (opt.noiseless_actions) append_action(plan_expert->noiseless_action(), env, *opt.noiseless_actions);
        healthy = !step_and_record(env, d, act, obs, next) && healthy;
        if (!more) expert->new_subtask(rng);  // generate_manipspace.py:139-143
      }
      if (healthy) break;
      ++redone;
      d.observations.resize(n_obs), d.next_observations.resize(n_obs), d.actions.resize(n_act);
      if (opt.noiseless_actions) opt.noiseless_actions->resize(n_clean);
      d.qpos.resize(n_qpos), d.qvel.resize(n_qvel);
      for (size_t c = 0; c < d.images.size(); ++c) d.images[c].resize(n_img[c]), d.next_images[c].resize(n_img[c]);
    }
    d.n += opt.episode_steps;
    d.timeouts.resize(size_t(d.n), 0);
    d.episode_ends.resize(size_t(d.n), 0);
    d.timeouts.back() = d.episode_ends.back() = 1;
  }
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "otql play: plan oracle (OGBench keyframe plans) on random subtasks, plan noise %g smoothed sigma %g "
                "steps, no random actions; %d episodes redone",
                opt.noise.level, opt.noise.smoothing, redone);
  d.generator = buf;
  return d;
}

TransitionData collect_demos(const std::string& task, const DemoOptions& opt) {
  auto owned = make_task(task);
  ManipEnv& env = manip_env(owned, task);
  enable_pixels(env, opt.pixels);
  const bool plan = opt.oracle == Oracle::Plan;
  auto expert = make_expert(env, opt.oracle, {opt.noise, 0.5});
  TransitionData d = empty_data(env,
                                plan ? "otql demos: plan oracle on the task, plan noise " + std::to_string(opt.noise)
                                     : "otql demos: scripted expert on the task, xi " + std::to_string(opt.noise),
                                opt.seed);
  std::mt19937_64 rng(opt.seed);
  std::vector<float> obs(size_t(d.obs_dim)), next(size_t(d.obs_dim)), act(size_t(d.act_dim));
  const int attempts = opt.max_attempts > 0 ? opt.max_attempts : 10 * opt.episodes;
  int kept = 0, attempt = 0;
  for (; attempt < attempts && kept < opt.episodes; ++attempt) {
    TransitionData ep = empty_data(env, "", 0);
    env.reset(rng(), obs.data());
    if (plan) expert->set_seed(rng());
    expert->solve_task();
    StepResult r;
    for (int t = 0; t < env.max_episode_steps(); ++t) {
      double a[5];
      expert->act(a);
      noisy_action(a, plan ? 0.0 : opt.noise, 0.0, rng, env, act.data());
      record_state(env, ep);
      record_images(env, ep.images);
      ep.observations.insert(ep.observations.end(), obs.begin(), obs.end());
      ep.actions.insert(ep.actions.end(), act.begin(), act.end());
      r = env.step(act.data(), next.data());
      record_images(env, ep.next_images);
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
    d.episode_ends.resize(size_t(d.n), 0);
    d.episode_ends.back() = 1;  // a kept episode ends at its success step
    for (size_t c = 0; c < d.images.size(); ++c) {
      d.images[c].insert(d.images[c].end(), ep.images[c].begin(), ep.images[c].end());
      d.next_images[c].insert(d.next_images[c].end(), ep.next_images[c].begin(), ep.next_images[c].end());
    }
  }
  if (kept < opt.episodes)
    throw std::runtime_error(task + ": only " + std::to_string(kept) + " of " + std::to_string(opt.episodes) +
                             " demonstrations succeeded in " + std::to_string(attempts) + " attempts");
  if (opt.attempts_used) *opt.attempts_used = attempt;
  return d;
}

bool has_plan_oracle(const std::string& task) {
  auto owned = make_task(task);
  auto* env = dynamic_cast<ManipEnv*>(owned.get());
  if (!env) return false;
  for (const auto& f : families())
    if (f.plan_expert && f.plan_expert(*env, {})) return true;
  return false;
}

}  // namespace otql::manip
