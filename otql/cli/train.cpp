// `otql train --config FILE [key=value ...]`: the YAML-configured runner.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>

#include "envs/registry.h"
#include "otql/cli/common.h"
#include "otql/core/config_describe.h"
#include "otql/core/stop_signal.h"
#include "otql/data/h5.h"
#include "otql/core/files.h"
#include "otql/core/machine.h"
#include "otql/core/run_dir.h"
#include "otql/runner/train.h"
#include "otql/serve/server.h"

namespace otql::cli {

namespace {
RunArgs g_train_args;

// rounds.source: external: the gRPC server the robot talks to, for the whole run. Its port is
// written to <run>/serve_port (serve.listen may ask for port 0).
Json train_with_source(const TrainConfig& cfg, const torch::Device& device, RunDir& run_dir, bool resume) {
  if (cfg.runner.mode != "rounds" || cfg.runner.rounds.source != "external") return run_training(cfg, device, run_dir, resume);
  serve::ServerOptions opt;
  opt.cfg = cfg.serve;
  opt.token = serve::read_token_file(cfg.serve.token_file);
  opt.episodes_dir = cfg.serve.episodes.empty() ? run_dir.file("episodes") : cfg.serve.episodes;
  opt.seed = uint64_t(cfg.runtime.seed) + 7;
  opt.rounds = true;  // GetSpec.rounds: new policy versions follow the episodes
  const auto env = make_task(cfg.task);
  opt.state_dim = env->observation_space().dim, opt.action_dim = env->action_space().dim;
  serve::PolicyServer server(opt, nullptr);
  write_file_atomic(run_dir.file("serve_port"), std::to_string(server.port()) + "\n");
  serve::ServerEpisodeSource source(server);
  auto summary = run_training(cfg, device, run_dir, resume, &source);
  server.shutdown(5);
  return summary;
}

bool g_resume = false;

int run_train() {
  if (g_resume) {
    // The run's own config.yaml decides everything; a different one would not resume it.
    if (g_train_args.out.empty()) throw std::invalid_argument("--resume: needs --out DIR (the run to continue)");
    if (!g_train_args.config.empty())
      throw std::invalid_argument("--resume: the run continues with its own config.yaml; drop --config");
    // The only overrides a resume takes are the budgets that extend a run (a finished one too).
    for (const auto& o : g_train_args.overrides) {
      const std::string key = o.substr(0, o.find('='));
      if (key != "runner.steps" && key != "runner.online.env_steps" && key != "runner.rounds.total_episodes")
        throw std::invalid_argument("--resume: " + o + ": a resumed run keeps its config.yaml; only runner.steps, "
                                    "runner.online.env_steps and runner.rounds.total_episodes may be raised to extend it");
    }
    const std::string file = g_train_args.out + "/config.yaml";
    if (!std::filesystem::exists(file)) throw std::invalid_argument(g_train_args.out + ": nothing to resume (no config.yaml)");
    const bool extend = !g_train_args.overrides.empty();
    if (std::filesystem::exists(g_train_args.out + "/summary.json") && !extend) {
      // Not an error: a sweep resumes every run it finds, finished or not.
      std::cerr << "otql: " << g_train_args.out << " is finished (summary.json): nothing to resume "
                << "(raise runner.steps=N to extend it)\n";
      return 0;
    }
    auto cfg = load_run_config<TrainConfig>(file, g_train_args.overrides);
    if (extend) {
      const auto before = load_run_config<TrainConfig>(file, {});
      if (cfg.runner.steps < before.runner.steps || cfg.runner.online.env_steps < before.runner.online.env_steps ||
          cfg.runner.rounds.total_episodes < before.runner.rounds.total_episodes)
        throw std::invalid_argument("--resume: a budget can only be raised (the run's config.yaml has runner.steps " +
                                    std::to_string(before.runner.steps) + ")");
    }
    apply_run_file_defaults(cfg, file);
    const torch::Device device(apply_runtime(cfg.runtime, file));
    validate_train_config(cfg, file);
    last_checkpoint(g_train_args.out);  // no checkpoint yet: say so before touching the logs
    RunDir run_dir({g_train_args.out, "", false, true}, "");
    spdlog::info("machine: {}", machine_line());
    if (extend) {
      // The extended budget becomes the run's own; the finished segment's summary is kept aside.
      const std::string summary = run_dir.file("summary.json");
      if (std::filesystem::exists(summary)) {
        const std::string kept = run_dir.file("summary.before-extension.json");
        std::filesystem::rename(summary, kept);
        spdlog::info("extending a finished run: its summary.json is now {}", kept);
      }
      write_file_atomic(file, dump_config(cfg));
      spdlog::info("extended to runner.steps {}, runner.online.env_steps {}", cfg.runner.steps, cfg.runner.online.env_steps);
    }
    StopSignals signals;
    write_summary_json(g_train_args.json, train_with_source(cfg, device, run_dir, true), config_settings("train", cfg));
    return 0;
  }
  const auto cfg = load_config<TrainConfig>(g_train_args.config, g_train_args.overrides);
  const torch::Device device(apply_runtime(cfg.runtime, g_train_args.config));
  // Bad inputs stop before a run directory exists: the task, the agent, the mode's needs, the
  // dataset's header.
  validate_train_config(cfg, g_train_args.config.empty() ? "<defaults>" : g_train_args.config, /*contents=*/true);
  RunDir run_dir({g_train_args.out, "train-" + cfg.agent.name, g_train_args.overwrite}, dump_config(cfg));
  spdlog::info("machine: {}", machine_line());
  StopSignals signals;  // SIGTERM / SIGINT: a final checkpoint, then exit 143 / 130
  write_summary_json(g_train_args.json, train_with_source(cfg, device, run_dir, false), config_settings("train", cfg));
  return 0;
}

struct EvalArgs {
  std::string run, checkpoint, json, device = "cpu";
  int64_t episodes = 0;  // 0: the run's runner.eval_episodes
  int64_t seed = -1;  // -1: the seed training evaluated this checkpoint's step with (eval_seed)
  int64_t nfe = 0, num_samples = 0;  // 0: the run's agent.flow.nfe / agent.num_samples
} g_eval;
const CLI::App* g_eval_app = nullptr;

int run_eval() {
  TrainConfig cfg;
  torch::Device device(torch::kCPU);
  try {
    device = torch::Device(g_eval.device);
  } catch (const std::exception&) {
    throw std::invalid_argument("--device: '" + g_eval.device + "' is not a device (cpu, cuda, cuda:N)");
  }
  // A bare name ("step_2000.pt") is looked up in the run's checkpoints/ when it is not a path here.
  std::string checkpoint = g_eval.checkpoint;
  if (!checkpoint.empty() && !std::filesystem::exists(checkpoint) &&
      std::filesystem::exists(g_eval.run + "/checkpoints/" + checkpoint))
    checkpoint = g_eval.run + "/checkpoints/" + checkpoint;
  // Inference-time settings (the NFE ablation evaluates one trained policy at several NFE).
  std::vector<std::string> overrides;
  if (g_eval.nfe > 0) overrides.push_back("agent.flow.nfe=" + std::to_string(g_eval.nfe));
  if (g_eval.num_samples > 0) overrides.push_back("agent.num_samples=" + std::to_string(g_eval.num_samples));
  int64_t step = 0;
  auto agent = load_run_agent(g_eval.run, checkpoint, cfg, device, overrides, &step);
  const int64_t episodes = g_eval.episodes > 0 ? g_eval.episodes : cfg.runner.eval_episodes;
  auto opt = eval_options(cfg, g_eval.seed >= 0 ? uint64_t(g_eval.seed) : eval_seed(cfg, step));
  opt.episodes = episodes;
  const auto r = evaluate(*agent, cfg.task, opt, device);
  std::cout << fmt::format("{} {}: success {:.3f}, return {:.1f}, length {:.1f}, NFE/action {:g}, {:.2f} ms/chunk\n",
                           cfg.task, cfg.agent.name, r.success_rate, r.mean_return, r.mean_length, r.nfe_per_action,
                           r.ms_per_chunk);
  Json row = Json::object();
  row.set("run", g_eval.run);
  row.set("task", cfg.task);
  row.set("agent", cfg.agent.name);
  row.set("episodes", episodes);
  // What was evaluated: the checkpoint file and its gradient step, and the episodes' seed.
  row.set("checkpoint", checkpoint.empty() ? last_checkpoint(g_eval.run) : checkpoint);
  row.set("step", step);
  row.set("seed", int64_t(opt.seed));
  if (g_eval.nfe > 0) row.set("nfe", g_eval.nfe);
  if (g_eval.num_samples > 0) row.set("num_samples", g_eval.num_samples);
  add_eval_fields(row, r);
  Json rows = Json::array();
  rows.push(row);
  write_report_json(g_eval.json, rows, option_settings(*g_eval_app));  // the run's own: its config.yaml
  return 0;
}
}  // namespace

void register_train(CLI::App& app, std::function<int()>& action) {
  auto* t = app.add_subcommand("train", "train an agent (offline, online, offline_to_online, rounds)");
  add_run_options(t, g_train_args, "train");
  t->add_flag("--resume", g_resume, "continue the killed run in --out from checkpoints/last");
  t->callback([&action] { action = run_train; });
  auto* e = app.add_subcommand("eval", "re-evaluate a saved policy of a run directory");
  g_eval_app = e;
  e->add_option("--run", g_eval.run, "run directory of `otql train`")->required()->check(CLI::ExistingDirectory);
  e->add_option("--checkpoint", g_eval.checkpoint,
                "checkpoint file, or its name in the run's checkpoints/ (default: checkpoints/last)");
  e->add_option("--episodes", g_eval.episodes, "episodes (default: the run's runner.eval_episodes)");
  e->add_option("--seed", g_eval.seed, "seed of the evaluation episodes (default: the one training used)");
  e->add_option("--nfe", g_eval.nfe, "Euler steps per action at inference (default: the run's agent.flow.nfe)")
      ->check(CLI::Range(int64_t(1), int64_t(1000)));
  e->add_option("--num-samples", g_eval.num_samples, "best-of-N candidates (default: the run's agent.num_samples)")
      ->check(CLI::Range(int64_t(1), int64_t(4096)));
  e->add_option("--device", g_eval.device, "cpu | cuda");
  e->add_option("--json", g_eval.json, "write the figures as JSON");
  e->callback([&action] { action = run_eval; });
}

}  // namespace otql::cli
