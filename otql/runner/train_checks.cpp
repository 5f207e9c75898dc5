// validate_train_config: everything checked before a run directory exists (train.h).
#include "otql/runner/train.h"

#include <cctype>
#include <filesystem>
#include <fstream>

#include "otql/core/errors.h"
#include "otql/core/machine.h"
#include "otql/core/rng_guard.h"
#include "otql/data/dataset.h"
#include "otql/data/h5.h"
#include "otql/runner/trainer.h"

namespace fs = std::filesystem;

namespace otql {

namespace {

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
  const fs::path want = fs::absolute(path, ec).lexically_normal(), cwd = fs::current_path(ec);
  const fs::path root = fs::path(OTQL_SOURCE_DIR) / "configs";
  for (fs::recursive_directory_iterator it(root, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind("collect_", 0) != 0 || it->path().extension() != ".yaml") continue;
    std::ifstream in(it->path());
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("path:", 0) != 0) continue;
      std::string v = line.substr(5);
      if (const auto hash = v.find(" #"); hash != std::string::npos) v.resize(hash);
      v.erase(0, v.find_first_not_of(" \t\"'"));
      v.erase(v.find_last_not_of(" \t\"'") + 1);
      // The collect config's path, as otql reads it: relative to that config's folder.
      const fs::path got = (fs::path(v).is_absolute() ? fs::path(v) : it->path().parent_path() / v).lexically_normal();
      if (got != want) continue;
      const fs::path rel = it->path().lexically_relative(cwd);  // as typed from here, if below here
      return !rel.empty() && *rel.begin() != ".." ? rel.string() : it->path().lexically_normal().string();
    }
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

}  // namespace otql
