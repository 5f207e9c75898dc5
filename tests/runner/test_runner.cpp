// The runner: config validation for agents and tasks, and a smoke test over the agent registry
// (every agent trains and evaluates for a few steps on a point-maze task).
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "envs/pointmaze/collect.h"
#include "otql/data/dataset.h"
#include "otql/core/run_dir.h"
#include "otql/runner/train.h"

using namespace otql;
namespace fs = std::filesystem;

TEST_CASE("a config naming an unknown agent or task fails with the known names", "[runner]") {
  CHECK_THROWS_WITH(load_config<TrainConfig>("", {"agent.name=td3"}),
                    Catch::Contains("agent.name: 'td3' is not one of: flow_bc, otql, fql, qc, ewfm, qam, qam_fql, qam_edit, ifql, fawac, fedit, cgql, qsm, dac, rebrac, sac, dsrl"));
  // Agent keys are validated against the chosen agent's own schema.
  CHECK_THROWS_WITH(load_config<TrainConfig>("", {"agent.name=flow_bc", "agent.num_samples=3"}),
                    Catch::Contains("agent.num_samples: unknown key"));
  CHECK_NOTHROW(load_config<TrainConfig>("", {"agent.name=otql", "agent.num_samples=3"}));
  auto cfg = load_config<TrainConfig>("", {"task=pointmaze-nowhere-task1", "dataset.path=x.h5"});
  RunDir rd({(fs::temp_directory_path() / "otql_runner_bad_task").string(), "t", true}, dump_config(cfg));
  CHECK_THROWS_WITH(run_training(cfg, torch::kCPU, rd), Catch::Contains("known: pointmaze-medium-task1"));
}

TEST_CASE("every registered agent trains and evaluates on a point-maze task", "[runner]") {
  torch::manual_seed(0);
  const auto dir = fs::temp_directory_path() / "otql_runner_smoke";
  fs::create_directories(dir);
  const auto data_path = (dir / "data.h5").string();
  write_dataset(data_path, pointmaze::collect_navigate("pointmaze-medium-task3", {4, 100, 0.5, 1}));
  for (const auto& name : agent_names()) {
    INFO(name);
    auto cfg = load_config<TrainConfig>(
        "", {"task=pointmaze-medium-task3", "dataset.path=" + data_path, "agent.name=" + name, "runner.steps=6",
             "runner.batch=16", "runner.horizon=2", "runner.eval_every=6", "runner.eval_episodes=2",
             "runner.log_every=3", "runner.checkpoint_every=6",
             (name == "rebrac" || name == "qsm" || name == "dac" || name == "sac") ? "agent.actor_hidden=[16]"
                                                                : "agent.flow.hidden=[16]"});  // no flow
    const auto out = (dir / name).string();
    fs::remove_all(out);
    {
      RunDir rd({out, name, false}, dump_config(cfg));
      run_training(cfg, torch::kCPU, rd);
    }
    CHECK(fs::exists(out + "/summary.json"));
    CHECK(fs::exists(out + "/eval.csv"));
    CHECK(fs::exists(out + "/checkpoints/step_6.pt"));
    std::ifstream last(out + "/checkpoints/last");
    std::string line;
    std::getline(last, line);
    CHECK(line == "step_6.pt");
    std::ifstream eval(out + "/eval.csv");
    int rows = 0;
    std::string header, row;
    while (std::getline(eval, line)) (rows++ == 0 ? header : row) = line;
    CHECK(rows == 2);  // header + one evaluation
    const auto fields = [](const std::string& l) {
      std::vector<std::string> f;
      std::stringstream ss(l);
      for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
      return f;
    };
    const auto names = fields(header), values = fields(row);
    REQUIRE(names.size() == values.size());
    REQUIRE(names.back() == "progress");
    const double progress = std::stod(values.back());
    const double success = std::stod(values[size_t(std::find(names.begin(), names.end(), "success_rate") - names.begin())]);
    CHECK(progress >= success);  // a successful episode counts as done; the point maze has no partial progress
    CHECK(progress <= 1.0);
    // `otql eval` path: the run directory alone re-creates the agent and its checkpoint.
    TrainConfig back;
    auto agent = load_run_agent(out, "", back, torch::kCPU);
    CHECK(back.agent.name == name);
    auto eo = eval_options(back, 5);
    eo.episodes = 1;
    const auto r = evaluate(*agent, back.task, eo, torch::kCPU);
    CHECK(r.mean_length > 0);
  }
  // A checkpoint of one agent does not load into another: a clear error naming the file.
  TrainConfig cfg;
  const auto bc_ckpt = (dir / "flow_bc" / "checkpoints" / "step_6.pt").string();
  CHECK_THROWS_WITH(load_run_agent((dir / "otql").string(), bc_ckpt, cfg, torch::kCPU),
                    Catch::Contains(bc_ckpt + ": ") && Catch::Contains("missing in the checkpoint"));
}

TEST_CASE("a resumed run's metrics follow its file's header when the new binary logs other metrics", "[runner]") {
  const auto dir = (fs::temp_directory_path() / "otql_metrics_resume").string();
  fs::remove_all(dir);
  {
    RunDir rd({dir, "m", false}, "seed: 0\n");
    rd.log_metrics(1, {{"loss", 1.5}, {"ess", 10}});
  }
  {
    RunDir rd({dir, "m", false, /*resume=*/true}, "seed: 0\n");
    // "ess" gone, "cond_match" new (a metric added after the run started): nan and dropped.
    rd.log_metrics(2, {{"cond_match", 0.5}, {"loss", 2.5}});
    rd.log_metrics(3, {{"cond_match", 0.6}, {"loss", 3.5}});
  }
  std::ifstream in(dir + "/metrics.csv");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  REQUIRE(lines.size() == 4);
  CHECK(lines[0] == "step,wall_time_s,loss,ess");
  auto fields = [](const std::string& l) {
    std::vector<std::string> f;
    std::stringstream ss(l);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    return f;
  };
  for (int k = 1; k < 4; ++k) REQUIRE(fields(lines[k]).size() == 4);
  CHECK(fields(lines[2])[2] == "2.5");
  CHECK(fields(lines[2])[3] == "nan");
  CHECK(fields(lines[3])[0] == "3");
  CHECK(fields(lines[3])[2] == "3.5");
  fs::remove_all(dir);
}

TEST_CASE("runner.obs_normalization: none gives the networks raw observations", "[runner]") {
  const auto dir = fs::temp_directory_path() / "otql_obs_norm";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto data_path = (dir / "data.h5").string();
  write_dataset(data_path, pointmaze::collect_navigate("pointmaze-medium-task3", {2, 100, 0.5, 1}));
  for (const std::string mode : {"dataset", "none"}) {
    INFO(mode);
    auto cfg = load_config<TrainConfig>(
        "", {"task=pointmaze-medium-task3", "dataset.path=" + data_path, "agent.name=flow_bc", "agent.flow.hidden=[8]",
             "runner.steps=2", "runner.batch=8", "runner.eval_every=100", "runner.eval_episodes=1",
             "runner.checkpoint_every=2", "runner.obs_normalization=" + mode});
    const auto out = (dir / mode).string();
    {
      RunDir rd({out, mode, false}, dump_config(cfg));
      run_training(cfg, torch::kCPU, rd);
    }
    TrainConfig back;
    auto agent = load_run_agent(out, "", back, torch::kCPU);
    CHECK(back.runner.obs_normalization == mode);
    torch::Tensor mean, sd;
    for (const auto& b : agent->model().named_buffers()) {
      if (b.key().size() >= 5 && b.key().compare(b.key().size() - 5, 5, ".mean") == 0) mean = b.value();
      if (b.key().size() >= 4 && b.key().compare(b.key().size() - 4, 4, ".std") == 0) sd = b.value();
    }
    REQUIRE(mean.defined());
    REQUIRE(sd.defined());
    const bool identity = torch::equal(mean, torch::zeros_like(mean)) && torch::equal(sd, torch::ones_like(sd));
    CHECK(identity == (mode == "none"));
  }
}
