// The registry smoke test across task families: every registered agent trains a few steps on
// every manipulation family's data (play data from the plan oracle; the online tasks' demos)
// and on the ant maze's (navigate data with a stand-in walking policy),
// checkpoints (the run's final evaluation: one episode), and its checkpoint acts on the family's
// observations. One test case per family, so that ctest runs them side by side; tagged [slow],
// so the sanitizer build (which runs "~[slow]") leaves them to the plain build. (The point
// maze's version is in test_runner.cpp.)
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>

#include "agents/agent.h"
#include "envs/locomotion/collect.h"
#include "envs/manip/collect.h"
#include "envs/registry.h"
#include "otql/core/run_dir.h"
#include "otql/data/dataset.h"
#include "otql/runner/train.h"

using namespace otql;
namespace fs = std::filesystem;

namespace {
void every_agent_on(const std::string& task) {
  const auto dir = fs::temp_directory_path() / ("otql_family_smoke_" + task);
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    const auto data_path = (dir / (task + ".h5")).string();
    if (task.rfind("antmaze-", 0) == 0) {  // navigate data with a stand-in low-level policy
      locomotion::AntNavigateOptions o;
      o.episodes = 1, o.episode_steps = 40, o.seed = 3;
      write_dataset(data_path, locomotion::collect_ant_navigate(task, o, [](const float*, float* a) {
                      for (int k = 0; k < 8; ++k) a[k] = 0.5f * float(k % 3) - 0.5f;
                    }));
    } else if (task == "arrange-boxes" || task == "open-microwave") {
      manip::DemoOptions o;
      o.episodes = 1, o.seed = 3;
      write_dataset(data_path, manip::collect_demos(task, o));
    } else {
      manip::PlayOptions o;
      o.episodes = 1, o.episode_steps = 40, o.seed = 3;
      write_dataset(data_path, manip::collect_play(task, o));
    }
    auto env = make_task(task);
    std::vector<float> obs(size_t(env->observation_space().dim));
    env->reset(1, obs.data());
    for (const auto& name : agent_names()) {
      INFO(task << " / " << name);
      const bool actor = name == "rebrac" || name == "qsm" || name == "dac" || name == "sac";
      auto cfg = load_config<TrainConfig>(
          "", {"task=" + task, "dataset.path=" + data_path, "agent.name=" + name, "runner.steps=3", "runner.batch=8",
               "runner.horizon=2", "runner.eval_every=1000", "runner.eval_episodes=1", "runner.log_every=3",
               "runner.checkpoint_every=3",
               actor ? "agent.actor_hidden=[8]" : "agent.flow.hidden=[8]"});
      const auto out = (dir / (task + "-" + name)).string();
      {
        RunDir rd({out, name, false}, dump_config(cfg));
        run_training(cfg, torch::kCPU, rd);
      }
      REQUIRE(fs::exists(out + "/checkpoints/step_3.pt"));
      TrainConfig back;
      auto agent = load_run_agent(out, "", back, torch::kCPU);
      torch::NoGradGuard g;
      const auto a = agent->act(torch::tensor(obs).view({1, -1}));
      CHECK(a.size(1) == 2 * env->action_space().dim);
      CHECK(a.abs().max().item<float>() <= 1.0f);
      CHECK(torch::isfinite(a).all().item<bool>());
      fs::remove_all(out);
    }
  }
}
}  // namespace

TEST_CASE("every registered agent trains, checkpoints and acts on cube-single", "[runner][families][slow]") { every_agent_on("cube-single-task1"); }
TEST_CASE("every registered agent trains, checkpoints and acts on cube-double", "[runner][families][slow]") { every_agent_on("cube-double-task1"); }
TEST_CASE("every registered agent trains, checkpoints and acts on cube-triple", "[runner][families][slow]") { every_agent_on("cube-triple-task1"); }
TEST_CASE("every registered agent trains, checkpoints and acts on scene", "[runner][families][slow]") { every_agent_on("scene-task1"); }
TEST_CASE("every registered agent trains, checkpoints and acts on puzzle-3x3", "[runner][families][slow]") { every_agent_on("puzzle-3x3-task1"); }
TEST_CASE("every registered agent trains, checkpoints and acts on arrange-boxes", "[runner][families][slow]") { every_agent_on("arrange-boxes"); }
TEST_CASE("every registered agent trains, checkpoints and acts on open-microwave", "[runner][families][slow]") { every_agent_on("open-microwave"); }
TEST_CASE("every registered agent trains, checkpoints and acts on antmaze", "[runner][families][slow]") { every_agent_on("antmaze-large-task1"); }
