// The agent interface and registry. The runner creates agents by name from YAML and never
// names a concrete agent; each agent is one file pair following its paper's equations.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "otql/core/config.h"
#include "otql/core/config_describe.h"
#include "otql/data/replay_buffer.h"

namespace otql {

using Metrics = std::vector<std::pair<std::string, double>>;

class ObsNormalizerImpl;
class VectorFieldImpl;
class CriticEnsembleImpl;
class MLPImpl;

// What act() computes, as data: `otql export` (otql/runner/export_policy.h) rebuilds it in
// TorchScript from these networks and checks the result against act_from_noise(). With
// s = normalizer(obs) and the noise [E, N, D] act() draws (D = H·da, N = num_samples):
//   flow:       candidate x = noise[:, n]; nfe Euler steps x += v(k/nfe, x | s)/nfe of `field`;
//               clamped to ±clip_value when `clip`; N > 1: the candidate of highest
//               mean_k critic_k(s, x)                                    (flow_bc, otql, qc, ewfm)
//   one_step:   clamp(actor([s, noise]), −1, 1)                          (fql)
//   noise_flow: [μ, log σ] = actor(s), log σ clamped to [−20, 2], w = noise_bound·tanh(μ + σ·noise),
//               then the flow path from w                                (dsrl)
struct ActPath {
  std::string kind;  // flow | one_step | noise_flow; empty: act() is not described
  ObsNormalizerImpl* normalizer = nullptr;
  VectorFieldImpl* field = nullptr;  // flow, noise_flow
  int64_t nfe = 1;
  bool clip = false;
  double clip_value = 1.0;
  int64_t num_samples = 1;
  CriticEnsembleImpl* critic = nullptr;  // flow with num_samples > 1
  MLPImpl* actor = nullptr;              // one_step, noise_flow
  double noise_bound = 1.0;              // noise_flow
};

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
  // act() from given noise [E, N, D]: the N standard-normal candidates per state that act()
  // itself draws (N = act_path().num_samples), so that its output for fixed noise can be
  // reproduced elsewhere (`otql export` records it). Each agent's act() is this on its draw.
  virtual torch::Tensor act_from_noise(const torch::Tensor& /*obs*/, const torch::Tensor& /*noise*/) {
    throw std::logic_error("this agent's act() takes no given noise");
  }
  virtual ActPath act_path() { return {}; }
  // Evaluation rollouts switch this on around their act() calls (otql/runner/rollout.h), for
  // agents that act differently there (sac: the deterministic tanh(μ), OGBench's temperature 0).
  virtual void set_evaluating(bool /*on*/) {}
  virtual int64_t nfe_per_chunk() const = 0;
  // Everything a checkpoint holds: networks and normalization buffers, and the optimizers.
  virtual torch::nn::Module& model() = 0;
  virtual std::vector<torch::optim::Optimizer*> optimizers() = 0;
  // Multiply-accumulates of one update at `batch`, counted from the network shapes, by
  // phase (`otql bench update`); empty where an agent does not count them.
  virtual Metrics update_macs(int64_t /*batch*/) const { return {}; }
};

// The noise act() draws, [E, n, d] standard normal on obs's device: one call, so the random
// stream is the same as drawing the E·n rows [E·n, d] at once.
inline torch::Tensor act_noise(const torch::Tensor& obs, int64_t n, int64_t d) {
  return torch::randn({obs.size(0) * n, d}, obs.options()).view({obs.size(0), n, d});
}
// The rows [E·n, d] of such noise after checking its shape against obs (n: the candidates
// the agent ranks; 1 where it ranks none).
torch::Tensor noise_rows(const torch::Tensor& obs, const torch::Tensor& noise, int64_t n, int64_t d);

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
  const torch::Tensor& mean() const { return mean_; }  // [1, do]
  const torch::Tensor& std() const { return std_; }

 private:
  torch::Tensor mean_, std_;
};
TORCH_MODULE(ObsNormalizer);

}  // namespace otql
