// Trainer: setup, resume, the step loop, the online phase and checkpoints (trainer.h).
#include "otql/runner/trainer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "otql/core/files.h"
#include "otql/core/stop_signal.h"
#include "otql/data/dataset.h"

namespace fs = std::filesystem;

namespace otql {

namespace {
bool crossed(int64_t before, int64_t now, int64_t every) { return every > 0 && before / every != now / every; }
}  // namespace

Json Trainer::run(bool resume) {
  setup();
  if (resume) restore();
  segment_start_ = last_console_ = std::chrono::steady_clock::now();
  segment_step0_ = st_.step;
  const int64_t offline_steps = rc_.mode == "online" ? 0 : rc_.steps;
  while (st_.step < offline_steps) {
    stop_if_signalled();
    step_once();
  }
  if (rc_.mode == "online" || rc_.mode == "offline_to_online") online_phase();
  if (rc_.mode == "rounds" && source_) external_rounds_phase(offline_steps);
  else if (rc_.mode == "rounds") rounds_phase(offline_steps);
  if (rc_.mode == "rounds" && !rc_.rounds.save_rollouts.empty()) save_rollouts();
  if (rc_.eval_every > 0 && (!st_.last || st_.last->step != st_.step)) evaluate_now();
  checkpoint_now();
  return write_summary();
}

void Trainer::setup() {
  if (rc_.tensorboard) tb_ = std::make_unique<EventWriter>(run_dir_.file("tb"));
  env_ = make_task(cfg_.task);
  const int64_t od = env_->observation_space().dim, ad = env_->action_space().dim;
  const bool online = rc_.mode != "offline";
  ReplayBufferOptions bo;
  bo.horizon = rc_.horizon, bo.gamma = rc_.gamma, bo.offline_ratio = rc_.offline_ratio;
  bo.online_capacity = online ? rc_.online.capacity : 0;
  bo.image_bytes = cfg_.observation.image_bytes();
  bo.sparse_reward = rc_.sparse_reward;
  buffer_ = std::make_unique<ReplayBuffer>(od, ad, bo);

  AgentContext ctx;
  ctx.obs_dim = od, ctx.act_dim = ad, ctx.horizon = rc_.horizon, ctx.gamma = rc_.gamma, ctx.device = device_;
  std::vector<float> am, as;
  if (!cfg_.dataset.path.empty()) {
    const bool pixels = reads_dataset_frames(cfg_);
    auto data = read_dataset(cfg_.dataset.path, od, ad, pixels);  // validate_train_config probed it
    relabel_single_task(
        data, [&](const float* o) { return env_->reward_from_obs(o); },
        [&](const float* o) { return env_->success_from_obs(o); });
    int64_t successes = 0;
    for (auto t : data.terminals) successes += t;
    spdlog::info("dataset {}: {} transitions, {} success states for {}", cfg_.dataset.path, data.n, successes,
                 cfg_.task);
    if (successes == 0 && rc_.mode != "online")
      spdlog::warn("dataset {}: no state in it passes {}'s success test, so every reward is a failure's and "
                   "offline RL has no success to propagate: check that the data reach this task's goal",
                   cfg_.dataset.path, cfg_.task);
    for (const auto& extra : cfg_.dataset.extra_paths) {  // e.g. the rollouts of a `rounds` run
      auto more = read_dataset(extra, od, ad, pixels);
      relabel_single_task(
          more, [&](const float* o) { return env_->reward_from_obs(o); },
          [&](const float* o) { return env_->success_from_obs(o); });
      spdlog::info("dataset {}: {} transitions appended", extra, more.n);
      if (rc_.mode != "online") buffer_->add_offline(more);
    }
    if (rc_.mode == "online") {  // statistics only: the online mode learns from its own data
      ReplayBuffer stats(od, ad, {rc_.horizon, rc_.gamma, 0, 0.5});
      stats.add_offline(data);
      stats.offline_stats(ctx.obs_mean, ctx.obs_std, am, as);
    } else {
      buffer_->add_offline(data);  // the buffer holds the only copy from here on
      buffer_->offline_stats(ctx.obs_mean, ctx.obs_std, am, as);
    }
  } else {
    // No data: statistics of a uniform distribution over the observation box (a base
    // checkpoint, if the agent loads one, brings its own).
    const auto& box = env_->observation_space();
    for (int k = 0; k < box.dim; ++k) {
      const double lo = box.low[size_t(k)], hi = box.high[size_t(k)];
      const bool bounded = std::isfinite(lo) && std::isfinite(hi);  // unbounded (e.g. velocities): raw
      ctx.obs_mean.push_back(bounded ? float(0.5 * (lo + hi)) : 0.f);
      ctx.obs_std.push_back(bounded ? float(std::max(1e-2, (hi - lo) / std::sqrt(12.0))) : 1.f);
    }
  }
  if (rc_.obs_normalization == "none")
    ctx.obs_mean.assign(ctx.obs_mean.size(), 0.f), ctx.obs_std.assign(ctx.obs_std.size(), 1.f);
  agent_ = make_run_agent(cfg_, *env_, ctx, *cfg_.agent.params);
  if (rc_.mode == "online" || rc_.mode == "offline_to_online")
    collector_ = std::make_unique<Collector>(cfg_.task, rc_.online.num_envs, torch::get_num_threads(),
                                             uint64_t(cfg_.runtime.seed), cfg_.observation.spec());
  fs::create_directories(run_dir_.file("checkpoints"));
}

void Trainer::restore() {
  const std::string ckpt = last_checkpoint(run_dir_.path());
  load_checkpoint(ckpt, *agent_, &st_, online_buffer(), collector_.get(), device_);
  run_dir_.truncate_csv_after("metrics.csv", st_.step);
  run_dir_.truncate_csv_after("eval.csv", st_.step);
  // rounds.source: external: the rounds after the checkpoint are read again from the store.
  const auto& ro = rc_.rounds;
  if (source_) run_dir_.truncate_csv_after("rounds.csv", (st_.episodes + ro.episodes_per_round - 1) / ro.episodes_per_round);
  run_dir_.set_elapsed_offset(st_.wall_s);
  spdlog::info("resumed from {} at step {} ({} env steps, {} episodes)", ckpt, st_.step, st_.env_steps,
               st_.episodes);
}

// One gradient step, then whatever the schedule asks for at the new step count.
void Trainer::step_once() {
  const int64_t before = st_.step;
  update();
  after(before);
}

void Trainer::update() {
  const auto m = agent_->update(buffer_->sample(rc_.batch, device_));
  if (st_.acc.empty())
    for (const auto& kv : m) st_.acc.push_back({kv.first, 0.0});
  for (size_t k = 0; k < m.size(); ++k) st_.acc[k].second += m[k].second;
  ++st_.acc_n;
  ++st_.step;
}

void Trainer::after(int64_t before) {
  if (crossed(before, st_.step, rc_.log_every)) log_row();
  else if (seconds_since(last_console_) >= kHeartbeatS) heartbeat();
  if (crossed(before, st_.step, rc_.eval_every)) evaluate_now();
  if (crossed(before, st_.step, rc_.checkpoint_every)) checkpoint_now();
}

void Trainer::online_phase() {
  const auto& on = rc_.online;
  while (st_.env_steps < on.env_steps) {
    stop_if_signalled();
    const bool uniform = on.warmup_policy == "uniform" && st_.env_steps < on.warmup_steps;
    const auto s = collector_->collect_chunk(*agent_, rc_.horizon, *buffer_, device_, uniform);
    st_.env_steps += s.steps;
    st_.episodes += s.episodes;
    st_.train_successes += s.successes;
    if (st_.env_steps <= on.warmup_steps || buffer_->online_size() + buffer_->offline_size() == 0) continue;
    const int64_t before = st_.step;
    for (int64_t k = 0; k < on.utd * s.chunks; ++k) update();
    after(before);
  }
}

// SIGTERM / SIGINT (otql/core/stop_signal.h): the state between two steps is checkpointed, as
// a periodic checkpoint would be, so `--resume` continues exactly; then the run stops.
void Trainer::stop_if_signalled() {
  const int sig = pending_stop_signal();
  if (sig == 0) return;
  checkpoint_now();
  const std::string name = sig == SIGTERM ? "SIGTERM" : sig == SIGINT ? "SIGINT" : "signal " + std::to_string(sig);
  spdlog::warn("{} at step {} ({} env steps): checkpoint {} written; continue with `otql train --resume --out {}`",
               name, st_.step, st_.env_steps, "step_" + std::to_string(st_.step) + ".pt", run_dir_.path());
  throw Stopped(sig, name + ": stopped at step " + std::to_string(st_.step) + " after a checkpoint (resume with --resume)");
}

void Trainer::checkpoint_now() {
  st_.wall_s = run_dir_.elapsed_s();
  const std::string name = "step_" + std::to_string(st_.step) + ".pt";
  save_checkpoint(run_dir_.file("checkpoints/" + name), *agent_, &st_, online_buffer(), collector_.get(), device_);
  write_file_atomic(run_dir_.file("checkpoints/last"), name + "\n");
  if (rc_.keep_checkpoints > 0) prune_checkpoints();
}

// runner.keep_checkpoints: the newest N step_*.pt stay (with their .crc32), older ones go;
// checkpoints/last always names a kept one, best.pt is not counted.
void Trainer::prune_checkpoints() const {
  std::vector<std::pair<int64_t, fs::path>> found;
  for (const auto& e : fs::directory_iterator(run_dir_.file("checkpoints"))) {
    const std::string n = e.path().filename().string();
    if (n.rfind("step_", 0) != 0 || e.path().extension() != ".pt") continue;
    try {
      found.push_back({std::stoll(n.substr(5)), e.path()});
    } catch (const std::exception&) {
    }
  }
  std::sort(found.begin(), found.end());
  for (size_t k = 0; k + size_t(rc_.keep_checkpoints) < found.size(); ++k) {
    fs::remove(found[k].second);
    fs::remove(found[k].second.string() + ".crc32");
  }
}

}  // namespace otql
