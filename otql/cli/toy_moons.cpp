// `otql toy moons`: the tilted two-moons study (OTQL paper Fig. 2).
#include <spdlog/spdlog.h>

#include "otql/runner/moons_study.h"
#include "otql/cli/common.h"
#include "otql/core/machine.h"
#include "otql/core/run_dir.h"

namespace otql::cli {

namespace {
RunArgs g_moons_args;
bool g_quick = false;

int run_moons() {
  std::vector<std::string> overrides = g_quick ? moons::quick_overrides() : std::vector<std::string>{};
  overrides.insert(overrides.end(), g_moons_args.overrides.begin(), g_moons_args.overrides.end());
  const auto cfg = load_config<moons::MoonsStudyConfig>(g_moons_args.config, overrides);
  const torch::Device device(apply_runtime(cfg.runtime, g_moons_args.config));
  RunDir run_dir({g_moons_args.out, "toy-moons", g_moons_args.overwrite}, dump_config(cfg));
  spdlog::info("machine: {}", machine_line());
  moons::run_study(cfg, device, run_dir, g_moons_args.json);
  return 0;
}
}  // namespace

void register_toy(CLI::App& app, std::function<int()>& action) {
  auto* toy = app.add_subcommand("toy", "toy studies");
  toy->require_subcommand(1);
  auto* moons = toy->add_subcommand("moons", "tilted two moons: I-CFM, OT-CFM, EWFM, wCOT-CFM at NFE 1/2/4/100");
  add_run_options(moons, g_moons_args, "toy-moons");
  moons->add_flag("--quick", g_quick, "small run (< 1 minute)");
  moons->callback([&action] { action = run_moons; });
}

}  // namespace otql::cli
