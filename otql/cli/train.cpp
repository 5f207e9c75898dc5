// `otql train --config FILE [key=value ...]`: the YAML-configured runner.
#include <spdlog/spdlog.h>

#include "envs/registry.h"
#include "otql/cli/common.h"
#include "otql/h5.h"
#include "otql/machine.h"
#include "otql/run_dir.h"
#include "otql/runner/train.h"

namespace otql::cli {

namespace {
RunArgs g_args;

int run_train() {
  const auto cfg = load_config<TrainConfig>(g_args.config, g_args.overrides);
  const auto device = apply_runtime(cfg.runtime, g_args.config);
  // Bad inputs stop before a run directory exists: the task name and the dataset file.
  make_task(cfg.task);
  if (!cfg.dataset.path.empty()) H5Reader probe(cfg.dataset.path);
  RunDir run_dir({g_args.out, "train-" + cfg.agent.name, g_args.overwrite}, dump_config(cfg));
  spdlog::info("machine: {}", machine_line());
  run_training(cfg, device, run_dir);
  return 0;
}
}  // namespace

void register_train(CLI::App& app, std::function<int()>& action) {
  auto* t = app.add_subcommand("train", "train an agent (offline mode) with periodic evaluation");
  add_run_options(t, g_args);
  t->callback([&action] { action = run_train; });
}

}  // namespace otql::cli
