// `otql collect`: writes an HDF5 dataset for a task: navigate-style data for the point mazes,
// play data (plan oracle), noisy data (closed-loop expert) or demonstrations for the manipulation
// tasks (envs/manip/collect.h).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>

#include "envs/locomotion/collect.h"
#include "envs/manip/collect.h"
#include "envs/pointmaze/collect.h"
#include "envs/registry.h"
#include "otql/cli/collect_config.h"
#include "otql/cli/common.h"
#include "otql/core/config_describe.h"
#include "otql/runner/walking_expert.h"
#include "otql/core/config.h"
#include "otql/core/machine.h"
#include "otql/core/run_dir.h"
#include "otql/core/runtime.h"
#include "otql/runner/train.h"

namespace otql::cli {

namespace {

RunArgs g_args;

int run_collect() {
  auto cfg = load_config<CollectConfig>(g_args.config, g_args.overrides);
  apply_runtime(cfg.runtime, g_args.config);
  register_custom_maze(cfg.maze, g_args.config);
  make_task(cfg.task);  // an unknown task stops before the run directory exists
  const bool ant = cfg.task.rfind("antmaze-", 0) == 0;
  const bool maze = cfg.task.rfind("pointmaze-", 0) == 0 || ant;
  const bool plans = !maze && manip::has_plan_oracle(cfg.task);
  if (cfg.mode.empty()) cfg.mode = maze ? "navigate" : plans ? "play" : "noisy";
  if (maze != (cfg.mode == "navigate"))
    throw ConfigError(g_args.config + ": mode: '" + cfg.mode + "' does not apply to " + cfg.task +
                      (maze ? " (mazes collect 'navigate' data)"
                            : " (manipulation tasks collect 'play', 'noisy' or 'demos')"));
  if (!plans && (cfg.mode == "play" || (cfg.mode == "demos" && cfg.demo_oracle == "plan")))
    throw ConfigError(g_args.config + ": " + cfg.task +
                      " has no plan oracle (OGBench's plan oracles cover cube, scene and puzzle): use mode 'noisy'" +
                      (cfg.mode == "demos" ? " or demo_oracle 'markov'" : ""));
  validate_observation(cfg.observation, cfg.task, g_args.config);
  // The ant's low-level policy: a trained walking expert, checked before any work.
  WalkingExpert expert;
  if (ant) {
    if (cfg.expert.empty())
      throw ConfigError(g_args.config + ": expert: " + cfg.task +
                        " needs the run directory of a walking expert (configs/antmaze/expert_ant_sac.yaml)");
    expert = load_walking_expert(cfg.expert, g_args.config + ": expert");
  }
  if (cfg.path.empty())
    cfg.path = "datasets/" + cfg.task + "-" + cfg.mode + (cfg.observation.pixels() ? "-pixels" : "") + "-seed" +
               std::to_string(cfg.runtime.seed) + ".h5";
  RunDir run_dir({g_args.out, "collect", g_args.overwrite}, dump_config(cfg));
  int demo_attempts = 0;
  // One call of the mode's collector for `episodes` episodes from `seed`.
  const auto generate = [&](int64_t episodes, uint64_t seed) {
    TransitionData data;
    if (cfg.mode == "navigate" && ant) {
      data = locomotion::collect_ant_navigate(cfg.task, {int(episodes), int(cfg.episode_steps), cfg.noise, 0.5, seed},
                                              expert.policy);
    } else if (cfg.mode == "navigate") {
      data = pointmaze::collect_navigate(cfg.task, {int(episodes), int(cfg.episode_steps), cfg.noise, seed});
    } else {
      manip::PixelOptions pixels;
      if (cfg.observation.pixels()) pixels = {int(cfg.observation.image_size), cfg.observation.cameras};
      if (cfg.mode == "play") {
        data = manip::collect_play(cfg.task, {int(episodes), int(cfg.episode_steps),
                                              {cfg.plan_noise, cfg.noise_smoothing}, seed, pixels});
      } else if (cfg.mode == "noisy") {
        data = manip::collect_noisy(cfg.task, {int(episodes), int(cfg.episode_steps), cfg.max_noise,
                                               cfg.random_action_prob, seed, pixels});
      } else {
        data = manip::collect_demos(cfg.task, {int(episodes), cfg.demo_noise,
                                               cfg.demo_oracle == "plan" ? manip::Oracle::Plan : manip::Oracle::Markov,
                                               0, seed, pixels, &demo_attempts});
        spdlog::info("the expert succeeded in {} of {} episodes at demo noise {} ({:.2f})", episodes, demo_attempts,
                     cfg.demo_noise, double(episodes) / std::max(demo_attempts, 1));
      }
    }
    return data;
  };
  const uint64_t seed = uint64_t(cfg.runtime.seed);
  TransitionData data;
  if (cfg.chunk_episodes <= 0) {
    data = generate(cfg.episodes, seed);
  } else {
    // Resumable: chunk c of chunk_episodes episodes from seed·1000003 + c, each written to
    // <path>.parts/ as it is done; a rerun keeps the parts already there, then all are joined.
    const auto parts = std::filesystem::path(cfg.path + ".parts");
    std::filesystem::create_directories(parts);
    const int64_t chunks = (cfg.episodes + cfg.chunk_episodes - 1) / cfg.chunk_episodes;
    std::vector<std::string> files;
    for (int64_t c = 0; c < chunks; ++c) {
      const int64_t n = std::min(cfg.chunk_episodes, cfg.episodes - c * cfg.chunk_episodes);
      char name[32];
      std::snprintf(name, sizeof(name), "part_%05lld.h5", static_cast<long long>(c));
      const auto file = (parts / name).string();
      files.push_back(file);
      if (std::filesystem::exists(file)) {
        spdlog::info("chunk {}/{}: {} is there, kept", c + 1, chunks, file);
        continue;
      }
      write_dataset(file, generate(n, seed * 1000003ull + uint64_t(c)));
      spdlog::info("chunk {}/{}: {} episodes written to {} ({:.0f} s so far)", c + 1, chunks, n, file,
                   run_dir.elapsed_s());
    }
    for (const auto& f : files) append_data(data, read_dataset(f, 0, 0, cfg.observation.pixels()));
    data.seed = int64_t(seed);
    data.generator += ", " + std::to_string(chunks) + " chunks of " + std::to_string(cfg.chunk_episodes) +
                      " episodes (seeds seed*1000003 + chunk)";
  }
  const double gen_s = run_dir.elapsed_s();
  if (auto dir = std::filesystem::path(cfg.path).parent_path(); !dir.empty()) std::filesystem::create_directories(dir);
  write_dataset(cfg.path, data);
  if (cfg.chunk_episodes > 0) std::filesystem::remove_all(cfg.path + ".parts");  // joined: the parts are done
  spdlog::info("wrote {} transitions ({} {} episodes) to {} in {:.1f} s (generation {:.1f} s, {:.0f} steps/s)", data.n,
               cfg.episodes, cfg.mode, cfg.path, run_dir.elapsed_s(), gen_s, double(data.n) / std::max(gen_s, 1e-9));
  Json summary = Json::object();
  summary.set("path", cfg.path);
  summary.set("transitions", data.n);
  summary.set("mode", cfg.mode);
  summary.set("generation_s", gen_s);
  summary.set("bytes", int64_t(std::filesystem::file_size(cfg.path)));
  summary.set("total_s", run_dir.elapsed_s());
  if (demo_attempts > 0) summary.set("demo_attempts", int64_t(demo_attempts));
  run_dir.write_summary(summary);
  write_summary_json(g_args.json, summary, config_settings("collect", cfg));
  return 0;
}

}  // namespace

void register_collect(CLI::App& app, std::function<int()>& action) {
  auto* c = app.add_subcommand("collect", "write an HDF5 dataset: navigate (point mazes), play, noisy or demos (manipulation)");
  add_run_options(c, g_args, "collect");
  c->callback([&action] { action = run_collect; });
}

}  // namespace otql::cli
