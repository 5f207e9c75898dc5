// `otql collect`: writes a navigate-style HDF5 dataset for a point-maze task.
#include <spdlog/spdlog.h>

#include <filesystem>

#include "envs/pointmaze/collect.h"
#include "envs/registry.h"
#include "otql/cli/common.h"
#include "otql/core/config.h"
#include "otql/core/machine.h"
#include "otql/core/run_dir.h"
#include "otql/core/runtime.h"

namespace otql::cli {

namespace {

struct CollectConfig {
  RuntimeConfig runtime;
  std::string task = "pointmaze-medium-task1";
  int64_t episodes = 1000;
  int64_t episode_steps = 1000;
  double noise = 0.5;
  std::string path;  // default: datasets/<maze>-navigate-seed<seed>.h5
  MazeConfig maze;   // optional custom grid

  template <class V>
  void visit(V& v) {
    runtime.visit(v);
    v("task", task);
    v.section("maze", maze);
    v("episodes", episodes, at_least(1));
    v("episode_steps", episode_steps, at_least(2));
    v("noise", noise, at_least(0));
    v("path", path);
  }
};

RunArgs g_args;

int run_collect() {
  auto cfg = load_config<CollectConfig>(g_args.config, g_args.overrides);
  apply_runtime(cfg.runtime, g_args.config);
  register_custom_maze(cfg.maze, g_args.config);
  make_task(cfg.task);  // an unknown task stops before the run directory exists
  if (cfg.path.empty()) cfg.path = "datasets/" + cfg.task + "-navigate-seed" + std::to_string(cfg.runtime.seed) + ".h5";
  RunDir run_dir({g_args.out, "collect", g_args.overwrite}, dump_config(cfg));
  pointmaze::NavigateOptions opt{int(cfg.episodes), int(cfg.episode_steps), cfg.noise, uint64_t(cfg.runtime.seed)};
  const auto data = pointmaze::collect_navigate(cfg.task, opt);
  const double gen_s = run_dir.elapsed_s();
  if (auto dir = std::filesystem::path(cfg.path).parent_path(); !dir.empty()) std::filesystem::create_directories(dir);
  write_dataset(cfg.path, data);
  spdlog::info("wrote {} transitions ({} episodes x {} steps) to {} in {:.1f} s (generation {:.1f} s)", data.n,
               cfg.episodes, cfg.episode_steps, cfg.path, run_dir.elapsed_s(), gen_s);
  Json summary = Json::object();
  summary.set("path", cfg.path);
  summary.set("transitions", data.n);
  summary.set("generation_s", gen_s);
  summary.set("total_s", run_dir.elapsed_s());
  run_dir.write_summary(summary);
  return 0;
}

}  // namespace

void register_collect(CLI::App& app, std::function<int()>& action) {
  auto* c = app.add_subcommand("collect", "write a navigate-style HDF5 dataset (noisy BFS expert)");
  add_run_options(c, g_args);
  c->callback([&action] { action = run_collect; });
}

}  // namespace otql::cli
