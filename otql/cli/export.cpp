// `otql export --run DIR --out FILE`: a run's policy as a self-contained TorchScript file
// (otql/runner/export_policy.h; loading and calling it from Python: python/README.md); with
// --agent-only, a run directory with the agent alone (export_agent_only).
#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>

#include "otql/cli/common.h"
#include "otql/runner/export_policy.h"

namespace otql::cli {

namespace {
struct ExportArgs {
  std::string run, checkpoint, out;
  bool overwrite = false, agent_only = false;
} g_export;

int run_export() {
  // Checked before any work: a policy file is never replaced by accident.
  if (std::filesystem::exists(g_export.out) && !g_export.overwrite)
    throw std::invalid_argument("--out: " + g_export.out + " exists (add --overwrite to replace it)");
  if (g_export.agent_only) {
    if (std::filesystem::exists(g_export.out)) {
      if (!std::filesystem::exists(std::filesystem::path(g_export.out) / "config.yaml"))
        throw std::invalid_argument("--out: " + g_export.out + " is not a run directory; not replaced");
      std::filesystem::remove_all(g_export.out);
    }
    const int64_t bytes = export_agent_only(g_export.run, g_export.checkpoint, g_export.out);
    std::cout << fmt::format("{}: the agent of {} alone ({} bytes; acting only, not resumable)\n", g_export.out,
                             g_export.run, bytes);
    return 0;
  }
  const auto r = export_policy(g_export.run, g_export.checkpoint, g_export.out);
  std::cout << fmt::format("{}: {} policy ({}) from {}, {} bytes; reloaded in LibTorch, max |diff| to the agent's "
                           "actions on {} examples: forward {:.2g}, act(seed) {:.2g}\n",
                           g_export.out, r.agent, r.kind, r.checkpoint, r.bytes, r.examples, r.forward_diff, r.act_diff);
  return 0;
}
}  // namespace

void register_export(CLI::App& app, std::function<int()>& action) {
  auto* e = app.add_subcommand("export", "write a run's policy as TorchScript (obs -> action chunk), callable from Python");
  e->add_option("--run", g_export.run, "run directory of `otql train`")->required()->check(CLI::ExistingDirectory);
  e->add_option("--out", g_export.out, "the policy file to write (.pt)")->required();
  e->add_option("--checkpoint", g_export.checkpoint,
                "a checkpoint of the run: a name in DIR/checkpoints/ (step_N.pt) or a path (default: checkpoints/last)");
  e->add_flag("--overwrite", g_export.overwrite, "replace an existing --out file");
  e->add_flag("--agent-only", g_export.agent_only,
              "write --out as a run directory holding only the agent (config.yaml + one checkpoint without the replay "
              "buffer): for sharing an expert or a policy to `otql eval` / `collect expert=` / `oracle`");
  e->callback([&action] { action = run_export; });
}

}  // namespace otql::cli
