// `otql pretrain --config FILE [key=value ...]`: the vision-language backbone of the VLA
// protocol, trained with an action head on several pixel datasets
// (otql/runner/pretrain.h); writes the backbone file that `vla.backbone` names.
#include <spdlog/spdlog.h>

#include "otql/cli/common.h"
#include "otql/core/config.h"
#include "otql/core/config_describe.h"
#include "otql/core/machine.h"
#include "otql/core/runtime.h"
#include "otql/core/run_dir.h"
#include "otql/runner/pretrain.h"

namespace otql::cli {

namespace {
RunArgs g_pretrain_args;

int run_pretrain_cmd() {
  const auto cfg = load_config<PretrainConfig>(g_pretrain_args.config, g_pretrain_args.overrides);
  const torch::Device device(apply_runtime(cfg.runtime, g_pretrain_args.config));
  validate_pretrain_config(cfg, g_pretrain_args.config.empty() ? "<defaults>" : g_pretrain_args.config);
  RunDir run_dir({g_pretrain_args.out, "pretrain", g_pretrain_args.overwrite}, dump_config(cfg));
  spdlog::info("machine: {}", machine_line());
  write_summary_json(g_pretrain_args.json, run_pretrain(cfg, device, run_dir), config_settings("pretrain", cfg));
  return 0;
}
}  // namespace

void register_pretrain(CLI::App& app, std::function<int()>& action) {
  auto* c = app.add_subcommand("pretrain", "train the VLA backbone (images + instruction + state) with an action head");
  add_run_options(c, g_pretrain_args, "pretrain");
  c->callback([&action] { action = run_pretrain_cmd; });
}

}  // namespace otql::cli
