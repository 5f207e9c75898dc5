#include "otql/runner/walking_expert.h"

#include <algorithm>

#include "envs/locomotion/ant.h"
#include "otql/core/config.h"
#include "otql/runner/train.h"

namespace otql {

WalkingExpert load_walking_expert(const std::string& dir, const std::string& where) {
  WalkingExpert e;
  TrainConfig cfg;
  try {
    e.agent = load_run_agent(dir, "", cfg, torch::kCPU);
  } catch (const std::exception& ex) {
    throw ConfigError(where + ": " + dir + ": " + ex.what());
  }
  if (cfg.task != "ant-xy") throw ConfigError(where + ": " + dir + " was trained on " + cfg.task + ", not ant-xy");
  e.agent->set_evaluating(true);  // the deterministic tanh(mean), OGBench's temperature 0
  Agent* agent = e.agent.get();
  constexpr int64_t in_dim = locomotion::kAntQpos + locomotion::kAntQvel;
  e.policy = [agent](const float* in, float* out) {
    torch::NoGradGuard no_grad;
    auto a = agent->act(torch::from_blob(const_cast<float*>(in), {1, in_dim}, torch::kFloat)).contiguous();
    std::copy(a.data_ptr<float>(), a.data_ptr<float>() + locomotion::kAntAct, out);
  };
  return e;
}

}  // namespace otql
