// The ant's walking expert as the navigate data use it: tests/assets/ant-expert is the agent alone
// (`otql export --agent-only`) of the SAC expert trained here by configs/antmaze/expert_ant_sac.yaml
// (docs/locomotion.md has its training curve). Measured with `otql oracle` (50 episodes a task,
// docs/results/antmaze-oracle/): the thresholds below sit under those rates with room for the
// small samples taken here.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "envs/locomotion/collect.h"
#include "otql/runner/walking_expert.h"

using namespace otql;

namespace {
const std::string kExpert = std::string(OTQL_SOURCE_DIR) + "/tests/assets/ant-expert";
}  // namespace

TEST_CASE("walking expert: reaches open-floor subgoals, and with the BFS oracle the task's goal", "[envs][ant][expert]") {
  const WalkingExpert e = load_walking_expert(kExpert, "tests/assets/ant-expert");
  // Subgoals one maze cell (4 m) away in a random direction, within 100 steps (10 s).
  const double reach = locomotion::subgoal_reach_rate(20, 0, 4.0, 100, e.policy);
  CHECK(reach >= 0.9);
  // A wrong input layout walks nowhere: the direction zeroed out, the subgoals are missed.
  const auto blind = [&](const float* in, float* out) {
    std::vector<float> x(in, in + 29);
    x[27] = x[28] = 0.f;
    e.policy(x.data(), out);
  };
  CHECK(locomotion::subgoal_reach_rate(20, 0, 4.0, 100, blind) <= 0.3);

  // Oracle + expert at zero noise on antmaze-large-task1 (the issue asks >= 90 % at 50 episodes;
  // 10 episodes here).
  const auto r = locomotion::oracle_success("antmaze-large-task1", 10, 0, 0.0, e.policy);
  INFO("successes " << r.successes << " of " << r.episodes << ", mean steps " << r.mean_success_steps);
  CHECK(r.unstable == 0);
  CHECK(r.successes >= 8);
  CHECK(r.mean_success_steps > 100);  // the large maze's task 1 is ~ 30 m of corridor
  CHECK(r.mean_success_steps < 1000);
  // Deterministic per seed.
  const auto again = locomotion::oracle_success("antmaze-large-task1", 3, 0, 0.0, e.policy);
  const auto first3 = locomotion::oracle_success("antmaze-large-task1", 3, 0, 0.0, e.policy);
  CHECK(again.successes == first3.successes);
  CHECK(again.mean_success_steps == first3.mean_success_steps);
  CHECK_THROWS_WITH(locomotion::oracle_success("pointmaze-large-task1", 1, 0, 0.0, e.policy),
                    Catch::Contains("antmaze"));
}
