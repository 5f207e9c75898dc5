// Options every work-running subcommand shares: --config FILE, key=value overrides, --out DIR,
// --json FILE, --overwrite; and the error-to-exit-code mapping (bad input: 2).
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

#include "otql/core/json.h"

namespace otql::cli {

struct RunArgs {
  std::string config;
  std::vector<std::string> overrides;
  std::string out;
  std::string json;
  bool overwrite = false;
};

// `config_name`: the subcommand's `otql config show --for` name, which its --help points to.
void add_run_options(CLI::App* app, RunArgs& args, const std::string& config_name);

// --json FILE of a command whose figures are its summary.json:
// {"machine", "settings": the resolved config (key path → value), "rows": [summary]}.
void write_summary_json(const std::string& path, const Json& summary, const Json& settings);

// The options of subcommand `app` as given (or their defaults) as a JSON object, option name →
// value: the "settings" of a --json whose command has no config file. Secrets (--token) are
// left out.
Json option_settings(const CLI::App& app);

// After a parse error: "did you mean 'train'?" for a mistyped subcommand, or "did you mean
// --episodes?" for a mistyped option of the subcommand given; "" when nothing is close.
std::string did_you_mean(CLI::App& app, int argc, char** argv);

// Runs `body`, mapping errors to exit codes: bad input (config, file, argument) → 2,
// numerical failure (NaN/Inf) → 3, anything else → 1. Prints one clear line.
int guarded(const std::function<int()>& body);

// Subcommand registration (one file each).
void register_toy(CLI::App& app, std::function<int()>& action);
void register_bench(CLI::App& app, std::function<int()>& action);
void register_list(CLI::App& app, std::function<int()>& action);
void register_collect(CLI::App& app, std::function<int()>& action);
void register_train(CLI::App& app, std::function<int()>& action);
void register_pretrain(CLI::App& app, std::function<int()>& action);  // the VLA backbone
void register_render(CLI::App& app, std::function<int()>& action);
void register_oracle(CLI::App& app, std::function<int()>& action);  // the navigate generator's success
void register_export(CLI::App& app, std::function<int()>& action);
void register_config(CLI::App& app, std::function<int()>& action);  // config show
void register_bench_rl(CLI::App* bench, std::function<int()>& action);  // update, act, env
void register_serve(CLI::App& app, std::function<int()>& action);        // serve, sim-client
void register_bench_serve(CLI::App* bench, std::function<int()>& action);

}  // namespace otql::cli
