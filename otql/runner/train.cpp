#include "otql/runner/train.h"
#include "otql/runner/tensorboard.h"

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>
#include <sys/resource.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "otql/data/dataset.h"
#include "otql/data/h5.h"
#include "otql/core/errors.h"
#include "otql/core/files.h"
#include "otql/core/stop_signal.h"
#include "otql/core/machine.h"
#include "otql/core/rng_guard.h"
#include "otql/core/run_dir.h"
#include "envs/manip/manip_env.h"

namespace fs = std::filesystem;

namespace otql {

void add_eval_fields(Json& j, const EvalResult& r) {
  j.set("success_rate", r.success_rate);
  j.set("mean_return", r.mean_return);
  j.set("mean_length", r.mean_length);
  j.set("nfe_per_action", r.nfe_per_action);
  j.set("ms_per_chunk", r.ms_per_chunk);
  j.set("unstable_episodes", r.unstable);
  j.set("progress", r.mean_progress);
}

void apply_run_file_defaults(TrainConfig& cfg, const std::string& file) {
  const YAML::Node root = YAML::LoadFile(file);
  if (!(root["runner"] && root["runner"]["eval_starts"])) cfg.runner.eval_starts = "fixed";
}

uint64_t eval_seed(const TrainConfig& cfg, int64_t step) {
  const uint64_t run = uint64_t(cfg.runtime.seed);
  if (cfg.runner.eval_starts == "fixed") return run + 1;
  // splitmix64 of (run, step): distinct, well-spread start seeds per evaluation.
  uint64_t z = (run + 1) * 0x9E3779B97F4A7C15ull + uint64_t(step) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return (z ^ (z >> 31)) >> 16;  // well inside the episode seeds' range (seed·100003 + e)
}

RolloutOptions eval_options(const TrainConfig& cfg, uint64_t seed) {
  RolloutOptions o;
  o.episodes = cfg.runner.eval_episodes;
  o.num_envs = cfg.runner.eval_envs;
  o.horizon = cfg.runner.horizon;
  o.seed = seed;
  o.threads = torch::get_num_threads();
  o.pixels = cfg.observation.spec();
  return o;
}

std::unique_ptr<Agent> make_run_agent(const TrainConfig& cfg, const Env& env, AgentContext ctx,
                                      const AgentParams& params) {
  const auto& entry = find_agent(cfg.agent.name);
  if (cfg.vla.backbone.empty()) return entry.make(params, ctx);
  if (!cfg.observation.pixels())
    throw std::invalid_argument("vla.backbone: a VLA policy reads the cameras' frames: set obs_mode: pixels");
  const VLAExpect expect{cfg.observation.image_size, int64_t(cfg.observation.cameras.size()), ctx.obs_dim};
  auto backbone = std::make_shared<const VLABackbone>(cfg.vla.backbone, expect);
  if (ctx.obs_mean.empty()) ctx.obs_mean.assign(size_t(ctx.obs_dim), 0.f), ctx.obs_std.assign(size_t(ctx.obs_dim), 1.f);
  AgentContext features = ctx;  // the wrapped agent sees the backbone's (normalized) features
  features.obs_dim = vla_feature_dim(*backbone);
  features.obs_mean.assign(size_t(features.obs_dim), 0.f), features.obs_std.assign(size_t(features.obs_dim), 1.f);
  std::string instruction = cfg.vla.instruction;
  if (instruction.empty())
    if (const auto* me = dynamic_cast<const manip::ManipEnv*>(&env)) instruction = me->instruction();
  // flow_bc (SFT) never reads next_obs: the backbone skips the successor frames there.
  return std::make_unique<VLAAgent>(entry.make(params, features), backbone, ctx, cfg.vla, instruction,
                                    cfg.agent.name != "flow_bc");
}

std::unique_ptr<Agent> copy_run_agent(const TrainConfig& cfg, Agent& agent) {
  KeepCpuRng keep;
  const auto env = make_task(cfg.task);
  AgentContext ctx;
  ctx.obs_dim = env->observation_space().dim, ctx.act_dim = env->action_space().dim;
  ctx.horizon = cfg.runner.horizon, ctx.gamma = cfg.runner.gamma, ctx.device = torch::kCPU;
  auto copy = make_run_agent(cfg, *env, ctx, *cfg.agent.params);  // statistics come with the buffers below
  torch::NoGradGuard no_grad;
  auto& from = agent.model();
  auto& to = copy->model();
  const auto params = from.named_parameters(true), buffers = from.named_buffers(true);
  for (auto& kv : to.named_parameters(true)) {
    const auto* src = params.find(kv.key());
    if (!src) throw std::logic_error("copy_run_agent: parameter " + kv.key() + " missing in the source");
    kv.value().copy_(*src);
  }
  for (auto& kv : to.named_buffers(true)) {
    const auto* src = buffers.find(kv.key());
    if (!src) throw std::logic_error("copy_run_agent: buffer " + kv.key() + " missing in the source");
    if (kv.value().sizes() != src->sizes()) kv.value().resize_(src->sizes());
    kv.value().copy_(*src);
  }
  return copy;
}

namespace {

// A pixel run reads the dataset's frames unless the dataset only gives statistics (online).
bool reads_dataset_frames(const TrainConfig& cfg) { return cfg.observation.pixels() && cfg.runner.mode != "online"; }

std::string error_text(const std::exception& e) {
  if (const auto* c = dynamic_cast<const c10::Error*>(&e)) return c->what_without_backtrace();
  return e.what();
}

// The agent as configured, built once on the CPU so that every constructor check (layer
// sizes, feature widths, a base checkpoint's shapes) fires before a run directory exists; the
// CPU random stream is left as it was, so the run itself draws the same numbers.
void dry_run_agent(const TrainConfig& cfg, const Env& env, const std::string& file) {
  AgentContext ctx;
  ctx.obs_dim = env.observation_space().dim, ctx.act_dim = env.action_space().dim;
  ctx.horizon = cfg.runner.horizon, ctx.gamma = cfg.runner.gamma, ctx.device = torch::kCPU;
  ctx.obs_mean.assign(size_t(ctx.obs_dim), 0.f), ctx.obs_std.assign(size_t(ctx.obs_dim), 1.f);
  KeepCpuRng keep;
  try {
    const auto params = cfg.agent.params ? cfg.agent.params : find_agent(cfg.agent.name).make_params();
    make_run_agent(cfg, env, ctx, *params);
  } catch (const ConfigError&) {
    throw;
  } catch (const std::exception& e) {
    throw ConfigError(file + ": agent: " + error_text(e));
  }
}

// The dataset's header against the task, the mode and the observation keys (no data read).
// The collect config under configs/ that writes `path` ("" if none does), for the error that
// says how to make a missing dataset.
std::string collect_config_for(const std::string& path) {
  std::error_code ec;
  const fs::path root = fs::path(OTQL_SOURCE_DIR) / "configs";
  for (fs::recursive_directory_iterator it(root, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind("collect_", 0) != 0 || it->path().extension() != ".yaml") continue;
    std::ifstream in(it->path());
    for (std::string line; std::getline(in, line);)
      if (line == "path: " + path || (fs::path(path).is_absolute() && line == "path: " + fs::relative(path, OTQL_SOURCE_DIR, ec).string()))
        return fs::relative(it->path(), OTQL_SOURCE_DIR, ec).string();
  }
  return "";
}

// The maze or task family a task name belongs to: the name without its "-task<K>" ending
// (pointmaze-large-task3 → pointmaze-large, cube-single-task2 → cube-single, arrange-boxes).
std::string task_family(const std::string& task) {
  const auto k = task.rfind("-task");
  if (k == std::string::npos || k + 5 >= task.size()) return task;
  for (size_t i = k + 5; i < task.size(); ++i)
    if (!std::isdigit(static_cast<unsigned char>(task[i]))) return task;
  return task.substr(0, k);
}

void probe_train_dataset(const TrainConfig& cfg, const Env& env, bool contents) {
  const auto& path = cfg.dataset.path;
  if (std::error_code ec; !fs::exists(path, ec)) {
    const std::string config = collect_config_for(path);
    throw H5Error(path + ": dataset.path: no such file; make it with `otql collect --config " +
                  (config.empty() ? "configs/<family>/collect_<...>.yaml path=" + path : config) + "`" +
                  (config.empty() ? " (collect configs: configs/pointmaze/collect_*.yaml, configs/manip/collect_*.yaml)" : ""));
  }
  const bool pixels = reads_dataset_frames(cfg);
  const auto h = probe_dataset(path, env.observation_space().dim, env.action_space().dim, pixels);
  if (contents) read_dataset(path, env.observation_space().dim, env.action_space().dim, false);  // every value checked
  // Data of another maze or family fit the shapes but train on the wrong states: refused.
  if (!cfg.dataset.any_task && !h.task.empty() && task_family(h.task) != task_family(cfg.task))
    throw ConfigError(path + ": the dataset was collected for " + h.task + " (" + task_family(h.task) +
                      "), the run's task is " + cfg.task + " (" + task_family(cfg.task) +
                      "); use that family's dataset, or set dataset.any_task=true to train on it anyway");
  // A dataset must hold at least one full action chunk (and two rows): fewer trains on nothing.
  const int64_t need = std::max<int64_t>(2, cfg.runner.horizon);
  if (cfg.runner.mode != "online" && h.n < need)
    throw H5Error(path + ": dataset 'observations' has " + std::to_string(h.n) + " rows; training needs at least " +
                  std::to_string(need) + " (two, and one action chunk of runner.horizon)");
  if (!pixels) return;
  const auto& ob = cfg.observation;
  if (h.image_size == 0)
    throw H5Error(path + ": images: the dataset has no frames (obs_mode: pixels needs a dataset collected with "
                  "obs_mode=pixels)");
  if (h.image_size != ob.image_size || h.cameras != ob.cameras) {
    std::string have, want;
    for (const auto& c : h.cameras) have += (have.empty() ? "" : ",") + c;
    for (const auto& c : ob.cameras) want += (want.empty() ? "" : ",") + c;
    throw H5Error(path + ": images: frames of " + have + " at " + std::to_string(h.image_size) + "x" +
                  std::to_string(h.image_size) + "; the config asks for " + want + " at image_size " +
                  std::to_string(ob.image_size));
  }
}

}  // namespace

void validate_train_config(const TrainConfig& cfg, const std::string& file, bool contents) {
  register_custom_maze(cfg.maze, file);
  std::unique_ptr<Env> env;
  try {
    env = make_task(cfg.task);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(file + ": task: " + e.what());
  }
  validate_observation(cfg.observation, cfg.task, file);
  if (!cfg.vla.backbone.empty()) {  // the backbone's own errors name vla.backbone and its file
    if (!cfg.observation.pixels())
      throw ConfigError(file + ": vla.backbone: a VLA policy reads the cameras' frames: set obs_mode: pixels");
    if (cfg.vla.cache_features && cfg.vla.augment_pad > 0)
      throw ConfigError(file + ": vla.cache_features: cached features need vla.augment_pad: 0");
    try {
      VLABackbone(cfg.vla.backbone, {cfg.observation.image_size, int64_t(cfg.observation.cameras.size()),
                                     env->observation_space().dim});
    } catch (const std::invalid_argument& e) {
      throw ConfigError(file + ": " + e.what());
    }
  }
  const auto& r = cfg.runner;
  {
    // A batch is sampled whole (chunks of horizon steps: s, a, s', reward and masks) and then
    // passes networks whose activations and gradients take several times that: a lower bound of
    // 8x the sampled floats, checked against the memory budget before anything is allocated.
    const int64_t od = env->observation_space().dim, ad = env->action_space().dim;
    const double row = 4.0 * double(r.horizon) * double(2 * od + ad + 3) * 8.0 +
                       (cfg.observation.pixels() ? 2.0 * double(cfg.observation.image_bytes()) : 0.0);
    const double need = row * double(r.batch);
    if (need > double(memory_budget()))
      throw ConfigError(file + ": runner.batch: " + std::to_string(r.batch) + " rows of " + std::to_string(r.horizon) +
                        "-step chunks need at least " + std::to_string(int64_t(need / double(1 << 20))) +
                        " MiB, over the memory budget of " + std::to_string(memory_budget() >> 20) +
                        " MiB (half the RAM); at most " + std::to_string(int64_t(double(memory_budget()) / row)));
  }
  dry_run_agent(cfg, *env, file);
  // The online ring is allocated up front: with frames it can outgrow the machine.
  if (r.mode != "offline" && cfg.observation.pixels()) {
    const int64_t per = 2 * cfg.observation.image_bytes() + 4096;
    if (r.online.capacity > memory_budget() / per)
      throw ConfigError(file + ": runner.online.capacity: " + std::to_string(r.online.capacity) + " transitions of " +
                        std::to_string(per / 1024) + " KiB (two frames each) exceed the memory budget of " +
                        std::to_string(memory_budget() >> 20) + " MiB (half the RAM); at most " +
                        std::to_string(memory_budget() / per));
  }
  if (cfg.dataset.path.empty() && (r.mode == "offline" || r.mode == "offline_to_online"))
    throw ConfigError(file + ": dataset.path: a dataset file is needed for runner.mode=" + r.mode);
  if (cfg.dataset.path.empty() && r.mode == "rounds" && r.steps > 0)
    throw ConfigError(file + ": dataset.path: runner.steps > 0 trains on a dataset before the first round");
  if (r.mode == "rounds" && r.rounds.source == "external") {
    if (cfg.serve.backend == "torchscript" && cfg.observation.pixels())
      throw ConfigError(file + ": serve.backend: torchscript serves state-observation policies only (the export of "
                        "`otql export`), not obs_mode: pixels; use serve.backend: agent");
    if (cfg.serve.backend == "torchscript" && cfg.runtime.device != "cpu")
      throw ConfigError(file + ": device: " + cfg.runtime.device + ": serve.backend: torchscript exports the CPU agent; "
                        "use serve.backend: agent (a CPU copy of the trained agent is served)");
    if (cfg.serve.tls_cert.empty() != cfg.serve.tls_key.empty())
      throw ConfigError(file + ": serve.tls_cert / serve.tls_key: give both or neither");
  }
  if (!cfg.dataset.path.empty()) probe_train_dataset(cfg, *env, contents);
  for (const auto& extra : cfg.dataset.extra_paths) {
    if (cfg.dataset.path.empty()) throw ConfigError(file + ": dataset.extra_paths: needs dataset.path as well");
    TrainConfig one = cfg;
    one.dataset.path = extra;
    probe_train_dataset(one, *env, contents);
  }
}

std::unique_ptr<Agent> load_run_agent(const std::string& run_dir, const std::string& checkpoint, TrainConfig& cfg,
                                      const torch::Device& device, const std::vector<std::string>& overrides,
                                      int64_t* step) {
  const std::string file = run_dir + "/config.yaml";
  cfg = load_config<TrainConfig>(file, overrides);
  apply_run_file_defaults(cfg, file);
  register_custom_maze(cfg.maze, file);
  auto env = make_task(cfg.task);
  AgentContext ctx;
  ctx.obs_dim = env->observation_space().dim, ctx.act_dim = env->action_space().dim;
  ctx.horizon = cfg.runner.horizon, ctx.gamma = cfg.runner.gamma, ctx.device = device;
  auto agent = make_run_agent(cfg, *env, ctx, *cfg.agent.params);  // statistics come from the checkpoint
  TrainState state;
  load_checkpoint(checkpoint.empty() ? last_checkpoint(run_dir) : checkpoint, *agent, step ? &state : nullptr, nullptr,
                  nullptr, device);
  if (step) *step = state.step;
  return agent;
}

namespace {

bool crossed(int64_t before, int64_t now, int64_t every) { return every > 0 && before / every != now / every; }

// One training run: the phases of the configured mode, driven by the counters in TrainState
// so that a resumed run picks up exactly where its checkpoint left off.
class Trainer {
 public:
  Trainer(const TrainConfig& cfg, const torch::Device& device, RunDir& run_dir, EpisodeSource* source)
      : cfg_(cfg), rc_(cfg.runner), device_(device), run_dir_(run_dir), source_(source) {}

  Json run(bool resume) {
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

 private:
  void setup() {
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

  void restore() {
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

  const ReplayBuffer* online_buffer() const { return rc_.mode == "offline" ? nullptr : buffer_.get(); }
  ReplayBuffer* online_buffer() { return rc_.mode == "offline" ? nullptr : buffer_.get(); }

  // One gradient step, then whatever the schedule asks for at the new step count.
  void step_once() {
    const int64_t before = st_.step;
    update();
    after(before);
  }

  void update() {
    const auto m = agent_->update(buffer_->sample(rc_.batch, device_));
    if (st_.acc.empty())
      for (const auto& kv : m) st_.acc.push_back({kv.first, 0.0});
    for (size_t k = 0; k < m.size(); ++k) st_.acc[k].second += m[k].second;
    ++st_.acc_n;
    ++st_.step;
  }

  void after(int64_t before) {
    if (crossed(before, st_.step, rc_.log_every)) log_row();
    else if (seconds_since(last_console_) >= kHeartbeatS) heartbeat();
    if (crossed(before, st_.step, rc_.eval_every)) evaluate_now();
    if (crossed(before, st_.step, rc_.checkpoint_every)) checkpoint_now();
  }

  void online_phase() {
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

  void rounds_phase(int64_t offline_steps) {
    const auto& ro = rc_.rounds;
    for (;;) {
      stop_if_signalled();
      const int64_t rounds_done = (st_.episodes + ro.episodes_per_round - 1) / ro.episodes_per_round;
      if (st_.step < offline_steps + rounds_done * ro.steps_per_round && buffer_->online_size() > 0) {
        step_once();
      } else if (st_.episodes < ro.total_episodes) {
        RolloutOptions o;
        o.episodes = std::min(ro.episodes_per_round, ro.total_episodes - st_.episodes);
        o.num_envs = rc_.online.num_envs;
        o.horizon = rc_.horizon;
        o.seed = uint64_t(cfg_.runtime.seed) * 7919 + 104729 + uint64_t(rounds_done);
        o.threads = torch::get_num_threads();
        o.pixels = cfg_.observation.spec();  // pixel runs: the agent sees the frames, the buffer keeps them
        const auto r = rollout_episodes(*agent_, cfg_.task, o, device_, buffer_.get());
        st_.episodes += o.episodes;
        st_.env_steps += int64_t(std::llround(r.mean_length * double(o.episodes)));
        st_.train_successes += int64_t(std::llround(r.success_rate * double(o.episodes)));
        spdlog::info("round {}: {} episodes, success {:.2f}; {} episodes, {} transitions collected", rounds_done + 1,
                     o.episodes, r.success_rate, st_.episodes, buffer_->online_size());
      } else {
        break;
      }
    }
  }

  // rounds.source: external. Before each round the current policy is checkpointed and served
  // as version <rounds done> (so a restarted run serves the same policy under the same version);
  // then the round's episodes are read from the source in arrival order, however long they take.
  // A run resumed mid-round re-reads that round's episodes from the store (the checkpoint holds
  // the buffer as it was before the round).
  void external_rounds_phase(int64_t offline_steps) {
    const auto& ro = rc_.rounds;
    for (;;) {
      stop_if_signalled();  // between steps and rounds (not while a round's episodes are awaited)
      const int64_t rounds_done = (st_.episodes + ro.episodes_per_round - 1) / ro.episodes_per_round;
      if (st_.step < offline_steps + rounds_done * ro.steps_per_round && buffer_->online_size() > 0) {
        step_once();
        continue;
      }
      if (st_.episodes >= ro.total_episodes) break;
      checkpoint_now();
      const auto version = uint64_t(rounds_done);
      source_->publish(*agent_, cfg_, version);
      spdlog::info("round {}: serving policy version {} (step {}); waiting for {} episodes", rounds_done + 1, version,
                   st_.step, std::min(ro.episodes_per_round, ro.total_episodes - st_.episodes));
      const int64_t n = std::min(ro.episodes_per_round, ro.total_episodes - st_.episodes);
      int64_t successes = 0, demos = 0, steps = 0, stale = 0;
      for (int64_t i = 0; i < n; ++i) {
        const auto ep = source_->wait_episode(st_.episodes + i);
        const auto& d = ep.data;
        // Pixel runs: the frames of each transition, camera after camera, as the buffer keeps them.
        const int64_t ib = buffer_->image_bytes();
        const size_t cams = d.images.size(), frame = cams ? size_t(ib) / cams : 0;
        if (ib > 0 && (cams != cfg_.observation.cameras.size() || frame * cams != size_t(ib) ||
                       d.images[0].size() != frame * size_t(d.n)))
          throw std::invalid_argument("rounds.source: external: episode " + std::to_string(st_.episodes + i) +
                                      " has no frames of this run's cameras");
        std::vector<uint8_t> img(static_cast<size_t>(ib)), next_img(static_cast<size_t>(ib));
        bool success = false;
        for (int64_t t = 0; t < d.n; ++t) {
          for (size_t k = 0; k < cams && ib > 0; ++k) {
            std::copy_n(d.images[k].begin() + long(size_t(t) * frame), frame, img.begin() + long(k * frame));
            std::copy_n(d.next_images[k].begin() + long(size_t(t) * frame), frame, next_img.begin() + long(k * frame));
          }
          buffer_->add_online(d.observations.data() + t * d.obs_dim, d.actions.data() + t * d.act_dim,
                              d.rewards[size_t(t)], d.next_observations.data() + t * d.obs_dim,
                              d.terminals[size_t(t)] != 0, t == d.n - 1, ib > 0 ? img.data() : nullptr,
                              ib > 0 ? next_img.data() : nullptr);
          success = success || d.terminals[size_t(t)] != 0;
        }
        successes += success, demos += ep.demo, steps += d.n;
        stale += !ep.demo && ep.policy_version != version;
      }
      st_.episodes += n;
      st_.env_steps += steps;
      st_.train_successes += successes;
      const double rate = double(successes) / double(n);
      spdlog::info("round {}: {} episodes ({} demos), success {:.2f}; {} episodes, {} transitions", rounds_done + 1, n,
                   demos, rate, st_.episodes, buffer_->online_size());
      if (stale) spdlog::warn("round {}: {} episodes report a policy version other than {}", rounds_done + 1, stale, version);
      const std::string csv_path = run_dir_.file("rounds.csv");
      const bool fresh = !fs::exists(csv_path);
      std::ofstream csv(csv_path, std::ios::app);
      if (fresh) csv << "round,first_episode,episodes,demos,successes,success_rate,served_version,other_version_episodes,step\n";
      csv << rounds_done + 1 << "," << st_.episodes - n << "," << n << "," << demos << "," << successes << "," << rate
          << "," << version << "," << stale << "," << st_.step << "\n";
      csv.flush();
      if (!csv) throw IoError(csv_path + ": round " + std::to_string(rounds_done + 1) + " could not be recorded (disk full?)");
    }
    checkpoint_now();
    source_->publish(*agent_, cfg_, uint64_t((st_.episodes + ro.episodes_per_round - 1) / ro.episodes_per_round));
  }

  // The rounds' episodes as a dataset (frames included) for a later stage's dataset.extra_paths.
  void save_rollouts() {
    auto d = buffer_->online_data(cfg_.observation.pixels() ? cfg_.observation.image_size : 0, cfg_.observation.cameras);
    d.task = cfg_.task, d.generator = "otql train rounds (runner.rounds.save_rollouts)", d.seed = cfg_.runtime.seed;
    if (const auto* me = dynamic_cast<const manip::ManipEnv*>(env_.get())) d.instruction = me->instruction();
    const auto& path = rc_.rounds.save_rollouts;
    if (auto dir = fs::path(path).parent_path(); !dir.empty()) fs::create_directories(dir);
    write_dataset(path, d);
    spdlog::info("wrote the {} collected transitions ({} episodes) to {}", d.n, st_.episodes, path);
  }

  void log_row() {
    if (st_.acc_n == 0) return;
    auto row = st_.acc;
    for (auto& kv : row) kv.second /= double(st_.acc_n);
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - segment_start_).count();
    row.push_back({"steps_per_s", double(st_.step - segment_step0_) / std::max(el, 1e-9)});
    row.push_back({"env_steps", double(st_.env_steps)});
    row.push_back({"episodes", double(st_.episodes)});
    row.push_back({"train_success", st_.episodes ? double(st_.train_successes) / double(st_.episodes) : 0.0});
    run_dir_.log_metrics(st_.step, row);
    if (tb_) {
      auto tagged = row;
      for (auto& kv : tagged) kv.first = "train/" + kv.first;
      tb_->scalars(st_.step, tagged);
    }
    spdlog::info("step {}: {} {:.4f}, {:.1f} steps/s, {} env steps, {}", st_.step, row[0].first, row[0].second,
                 row[row.size() - 4].second, st_.env_steps, progress());
    last_console_ = std::chrono::steady_clock::now();
    for (auto& kv : st_.acc) kv.second = 0;
    st_.acc_n = 0;
  }

  // Gradient steps the whole command will take (the online phase's from its env steps), for
  // the progress and ETA of the console lines.
  int64_t planned_steps() const {
    const int64_t offline = rc_.mode == "online" ? 0 : rc_.steps;
    const auto& on = rc_.online;
    const int64_t chunks = (std::max<int64_t>(0, on.env_steps - on.warmup_steps) + rc_.horizon - 1) / rc_.horizon;
    if (rc_.mode == "online" || rc_.mode == "offline_to_online") return offline + on.utd * chunks;
    if (rc_.mode == "rounds") {
      const auto& ro = rc_.rounds;
      return offline + (ro.total_episodes + ro.episodes_per_round - 1) / ro.episodes_per_round * ro.steps_per_round;
    }
    return offline;
  }

  // "step/total (p%), ETA 12m30s": from this segment's wall time per step, evaluations included.
  std::string progress() const {
    const int64_t total = std::max<int64_t>(planned_steps(), 1), done = st_.step - segment_step0_;
    const double el = seconds_since(segment_start_);
    std::string eta = "ETA -";
    if (done > 0) {
      const auto left = int64_t(std::llround(el / double(done) * double(std::max<int64_t>(0, total - st_.step))));
      eta = left >= 3600 ? fmt::format("ETA {}h{:02d}m", left / 3600, left / 60 % 60)
                         : fmt::format("ETA {}m{:02d}s", left / 60, left % 60);
    }
    return fmt::format("{}/{} ({:.0f}%), {}", st_.step, total, 100.0 * double(st_.step) / double(total), eta);
  }

  // Between log rows, a line at least every kHeartbeatS so that a slow run never looks hung.
  void heartbeat() {
    spdlog::info("step {}: {} env steps, {}", st_.step, st_.env_steps, progress());
    last_console_ = std::chrono::steady_clock::now();
  }

  static double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  }

  void evaluate_now() {
    const auto r = evaluate(*agent_, cfg_.task, eval_options(cfg_, eval_seed(cfg_, st_.step)), device_);
    const bool fresh = !fs::exists(run_dir_.file("eval.csv"));
    // A run resumed from before the progress column existed keeps its file's columns.
    bool with_progress = true;
    if (!fresh) {
      std::ifstream in(run_dir_.file("eval.csv"));
      std::string header;
      std::getline(in, header);
      with_progress = header.find(",progress") != std::string::npos;
    }
    std::ofstream csv(run_dir_.file("eval.csv"), std::ios::app);
    if (fresh)
      csv << "step,env_steps,episodes,wall_time_s,success_rate,mean_return,mean_length,nfe_per_action,ms_per_chunk,"
             "unstable,progress\n";
    csv << st_.step << "," << st_.env_steps << "," << st_.episodes << "," << run_dir_.elapsed_s() << ","
        << r.success_rate << "," << r.mean_return << "," << r.mean_length << "," << r.nfe_per_action << ","
        << r.ms_per_chunk << "," << r.unstable;
    if (with_progress) csv << "," << r.mean_progress;
    csv << "\n";
    csv.flush();
    if (!csv) throw IoError(run_dir_.file("eval.csv") + ": the evaluation of step " + std::to_string(st_.step) +
                            " could not be written (disk full?); earlier rows are intact");
    if (tb_)
      tb_->scalars(st_.step, {{"eval/success_rate", r.success_rate}, {"eval/mean_return", r.mean_return},
                              {"eval/mean_length", r.mean_length}, {"eval/progress", r.mean_progress},
                              {"eval/ms_per_chunk", r.ms_per_chunk}, {"eval/env_steps", double(st_.env_steps)}});
    spdlog::info("eval step {}: success {:.2f}, progress {:.2f}, return {:.1f}, length {:.0f}, {:.2f} ms/chunk", st_.step,
                 r.success_rate, r.mean_progress, r.mean_return, r.mean_length, r.ms_per_chunk);
    last_console_ = std::chrono::steady_clock::now();
    st_.last = EvalRow{st_.step, st_.env_steps, st_.episodes, r};
    if (!st_.best || r.success_rate > st_.best->r.success_rate) {
      st_.best = st_.last;
      if (rc_.keep_best_checkpoint) save_checkpoint(run_dir_.file("checkpoints/best.pt"), *agent_, &st_, nullptr, nullptr, device_);
    }
  }

  // SIGTERM / SIGINT (otql/core/stop_signal.h): the state between two steps is checkpointed, as
  // a periodic checkpoint would be, so `--resume` continues exactly; then the run stops.
  void stop_if_signalled() {
    const int sig = pending_stop_signal();
    if (sig == 0) return;
    checkpoint_now();
    const std::string name = sig == SIGTERM ? "SIGTERM" : sig == SIGINT ? "SIGINT" : "signal " + std::to_string(sig);
    spdlog::warn("{} at step {} ({} env steps): checkpoint {} written; continue with `otql train --resume --out {}`",
                 name, st_.step, st_.env_steps, "step_" + std::to_string(st_.step) + ".pt", run_dir_.path());
    throw Stopped(sig, name + ": stopped at step " + std::to_string(st_.step) + " after a checkpoint (resume with --resume)");
  }

  void checkpoint_now() {
    st_.wall_s = run_dir_.elapsed_s();
    const std::string name = "step_" + std::to_string(st_.step) + ".pt";
    save_checkpoint(run_dir_.file("checkpoints/" + name), *agent_, &st_, online_buffer(), collector_.get(), device_);
    write_file_atomic(run_dir_.file("checkpoints/last"), name + "\n");
    if (rc_.keep_checkpoints > 0) prune_checkpoints();
  }

  // runner.keep_checkpoints: the newest N step_*.pt stay (with their .crc32), older ones go;
  // checkpoints/last always names a kept one, best.pt is not counted.
  void prune_checkpoints() const {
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

  static Json row_json(const std::optional<EvalRow>& e) {
    Json j = Json::object();
    if (!e) return j;
    j.set("step", e->step);
    j.set("env_steps", e->env_steps);
    j.set("episodes", e->episodes);
    add_eval_fields(j, e->r);
    return j;
  }

  Json write_summary() {
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - segment_start_).count();
    Json summary = Json::object();
    summary.set("task", cfg_.task);
    summary.set("agent", cfg_.agent.name);
    summary.set("mode", rc_.mode);
    summary.set("seed", cfg_.runtime.seed);
    summary.set("steps", st_.step);
    summary.set("env_steps", st_.env_steps);
    summary.set("episodes", st_.episodes);
    summary.set("train_successes", st_.train_successes);  // successes among the collected episodes
    summary.set("final", row_json(st_.last));
    summary.set("best", row_json(st_.best));
    summary.set("wall_time_s", run_dir_.elapsed_s());
    summary.set("gradient_steps_per_s", double(st_.step - segment_step0_) / std::max(el, 1e-9));
    // Memory: each transition is stored once (chunks are gathered at sampling time).
    summary.set("buffer_bytes_per_transition", buffer_->bytes_per_transition());
    summary.set("buffer_transitions", buffer_->offline_size() + buffer_->online_size());
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    summary.set("peak_rss_mb", double(ru.ru_maxrss) / 1024.0);  // ru_maxrss is in KiB on Linux
    summary.set("machine", machine_info());
    run_dir_.write_summary(summary);
    return summary;
  }

  const TrainConfig& cfg_;
  const RunnerConfig& rc_;
  torch::Device device_;
  RunDir& run_dir_;
  std::unique_ptr<Env> env_;
  std::unique_ptr<ReplayBuffer> buffer_;
  std::unique_ptr<EventWriter> tb_;  // runner.tensorboard: <run>/tb/events.out.tfevents.*
  std::unique_ptr<Agent> agent_;
  std::unique_ptr<Collector> collector_;
  EpisodeSource* source_ = nullptr;
  TrainState st_;
  std::chrono::steady_clock::time_point segment_start_, last_console_;
  int64_t segment_step0_ = 0;
  static constexpr double kHeartbeatS = 60;
};

}  // namespace

Json run_training(const TrainConfig& cfg, const torch::Device& device, RunDir& run_dir, bool resume,
                  EpisodeSource* source) {
  validate_train_config(cfg, run_dir.file("config.yaml"));
  if (cfg.runner.mode == "rounds" && cfg.runner.rounds.source == "external" && !source)
    throw ConfigError(run_dir.file("config.yaml") + ": runner.rounds.source: external needs the episode server");
  return Trainer(cfg, device, run_dir, source).run(resume);
}

}  // namespace otql
