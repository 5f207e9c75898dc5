// `otql oracle`: how well the navigate data's generator solves the tasks themselves: the BFS
// oracle's subgoals and a walking expert (envs/locomotion/collect.h oracle_success), per task of
// an ant maze, and the expert's subgoal reach rate on open floor. Prints a table; --json writes
// {"machine", "rows": [...]}.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <iostream>

#include "envs/registry.h"
#include "otql/cli/common.h"
#include "otql/runner/walking_expert.h"
#include "otql/core/config.h"
#include "otql/core/machine.h"

namespace otql::cli {

namespace {

struct OracleArgs {
  std::string expert, task, json;
  int episodes = 50, subgoal_trials = 100;
  double noise = 0;
  uint64_t seed = 0;
};

OracleArgs g_oracle;

int run_oracle() {
  const OracleArgs& a = g_oracle;
  // A maze name (antmaze-large) means its five tasks; a task name means that task.
  std::vector<std::string> tasks;
  if (a.task.rfind("antmaze-", 0) != 0)
    throw ConfigError("--task: " + a.task + ": the oracle's success is measured on the ant mazes (antmaze-<maze>[-taskK])");
  if (a.task.find("-task") != std::string::npos) {
    tasks.push_back(a.task);
  } else {
    for (int k = 1; k <= 5; ++k) tasks.push_back(a.task + "-task" + std::to_string(k));
  }
  for (const auto& t : tasks) make_task(t);  // an unknown maze stops before any work
  const WalkingExpert expert = otql::load_walking_expert(a.expert, "--expert");

  Json rows = Json::array();
  std::printf("%-24s %8s %9s %10s %8s %8s\n", "task", "episodes", "successes", "rate", "steps", "seconds");
  for (const auto& t : tasks) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = locomotion::oracle_success(t, a.episodes, a.seed, a.noise, expert.policy);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double rate = double(r.successes) / std::max(r.episodes, 1);
    std::printf("%-24s %8d %9d %10.3f %8.1f %8.1f\n", t.c_str(), r.episodes, r.successes, rate, r.mean_success_steps, s);
    Json row = Json::object();
    row.set("task", t);
    row.set("episodes", int64_t(r.episodes));
    row.set("successes", int64_t(r.successes));
    row.set("success_rate", rate);
    row.set("mean_success_steps", r.mean_success_steps);
    row.set("unstable", int64_t(r.unstable));
    row.set("noise", a.noise);
    row.set("seconds", s);
    rows.push(row);
    if (r.unstable > 0) spdlog::warn("{}: {} episodes became unstable", t, r.unstable);
  }
  if (a.subgoal_trials > 0) {
    const double rate = locomotion::subgoal_reach_rate(a.subgoal_trials, a.seed, 4.0, 100, expert.policy);
    std::printf("subgoal reach (open floor, 4 m, <= 100 steps): %.3f over %d trials\n", rate, a.subgoal_trials);
    Json row = Json::object();
    row.set("task", "subgoal-4m-100-steps");
    row.set("episodes", int64_t(a.subgoal_trials));
    row.set("success_rate", rate);
    rows.push(row);
  }
  Json settings = Json::object();
  settings.set("expert", a.expert);
  settings.set("episodes", int64_t(a.episodes));
  settings.set("noise", a.noise);
  settings.set("seed", int64_t(a.seed));
  write_report_json(a.json, rows, settings);
  return 0;
}

}  // namespace

void register_oracle(CLI::App& app, std::function<int()>& action) {
  auto* o = app.add_subcommand("oracle", "the navigate generator on the tasks: BFS oracle + walking expert success per ant-maze task");
  o->add_option("--expert", g_oracle.expert, "the walking expert's run directory (configs/antmaze/expert_ant_sac.yaml)")
      ->required();
  o->add_option("--task", g_oracle.task, "an ant maze (antmaze-large: its five tasks) or one task (antmaze-large-task1)")
      ->required();
  o->add_option("--episodes", g_oracle.episodes, "episodes per task")->check(CLI::Range(1, 100000));
  o->add_option("--noise", g_oracle.noise, "Gaussian noise on the expert's action (the data's: 0.2)")->check(CLI::Range(0.0, 10.0));
  o->add_option("--seed", g_oracle.seed, "episode k resets with seed + k");
  o->add_option("--subgoal-trials", g_oracle.subgoal_trials, "open-floor subgoal trials (0: none)")->check(CLI::Range(0, 100000));
  o->add_option("--json", g_oracle.json, "write the rows as JSON");
  o->callback([&action] { action = run_oracle; });
}

}  // namespace otql::cli
