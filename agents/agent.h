// The agent interface and registry. The runner creates agents by name from YAML and never
// names a concrete agent; each agent is one file pair following its paper's equations.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "otql/core/config.h"
#include "otql/core/config_describe.h"
#include "otql/data/replay_buffer.h"

namespace otql {

using Metrics = std::vector<std::pair<std::string, double>>;

// What an agent needs to know about its task and data.
struct AgentContext {
  int64_t obs_dim = 0, act_dim = 0, horizon = 1;
  double gamma = 0.99;
  torch::Device device = torch::kCPU;
  std::vector<float> obs_mean, obs_std;  // normalization statistics of the offline data
};

class Agent {
 public:
  virtual ~Agent() = default;
  virtual Metrics update(const ChunkBatch& batch) = 0;
  // obs [E, do] → action chunks [E, H·da] in [−1, 1] (no gradient).
  virtual torch::Tensor act(const torch::Tensor& obs) = 0;
  // Pixel runs: the same with the observations' frames, uint8 [E, image_bytes] (cameras one
  // after the other, S×S×3 each). State-only agents ignore them.
  virtual torch::Tensor act_with_images(const torch::Tensor& obs, const torch::Tensor& /*images*/) {
    return act(obs);
  }
  virtual int64_t nfe_per_chunk() const = 0;
  // Everything a checkpoint holds: networks and normalization buffers, and the optimizers.
  virtual torch::nn::Module& model() = 0;
  virtual std::vector<torch::optim::Optimizer*> optimizers() = 0;
  // Multiply-accumulates of one update at `batch`, counted from the network shapes, by
  // phase (`otql bench update`); empty where an agent does not count them.
  virtual Metrics update_macs(int64_t /*batch*/) const { return {}; }
};

// An agent's hyperparameters, type-erased so that the runner's config can hold any of them.
struct AgentParams {
  virtual ~AgentParams() = default;
  virtual void read(ConfigReader& r) = 0;
  virtual void write(ConfigWriter& w) = 0;
  virtual void describe(ConfigDescriber& d) = 0;
};
template <class C>
struct AgentParamsOf : AgentParams {
  C cfg;
  void read(ConfigReader& r) override { cfg.visit(r); }
  void write(ConfigWriter& w) override { cfg.visit(w); }
  void describe(ConfigDescriber& d) override { cfg.visit(d); }
};

struct AgentEntry {
  std::string name, description;
  std::function<std::shared_ptr<AgentParams>()> make_params;
  std::function<std::unique_ptr<Agent>(const AgentParams&, const AgentContext&)> make;
};

const std::vector<AgentEntry>& registered_agents();
std::vector<std::string> agent_names();
const AgentEntry& find_agent(const std::string& name);  // throws, listing the known names

// The `agent:` section of a run config: `name` picks the agent, its keys sit beside it.
struct AgentSection {
  std::string name = "otql";
  std::shared_ptr<AgentParams> params;

  void visit(ConfigReader& v) {
    v("name", name, one_of(agent_names()));
    params = find_agent(name).make_params();
    params->read(v);
  }
  void visit(ConfigWriter& v) {
    v("name", name);
    if (!params) params = find_agent(name).make_params();
    params->write(v);
  }
  void visit(ConfigDescriber& v) {
    v("name", name, one_of(agent_names()));
    // The pass over the defaults lists the chosen agent's keys with that agent's defaults.
    const std::string agent = v.follow("name", name);
    const auto p = params && agent == name ? params : find_agent(agent).make_params();
    v.scoped(agent, [&] { p->describe(v); });
  }
};

// Normalizes observations with the context's statistics, kept as buffers of the model.
class ObsNormalizerImpl : public torch::nn::Module {
 public:
  explicit ObsNormalizerImpl(const AgentContext& ctx);
  torch::Tensor forward(const torch::Tensor& obs) { return (obs - mean_) / std_; }

 private:
  torch::Tensor mean_, std_;
};
TORCH_MODULE(ObsNormalizer);

}  // namespace otql
