#include "otql/runner/rollout.h"

#include <chrono>

#include "otql/core/archive.h"

namespace otql {

std::vector<c10::Device> random_devices(const torch::Device& device) {
  std::vector<c10::Device> out{c10::Device(torch::kCPU)};
  if (!device.is_cpu()) out.push_back(c10::Device(device.type()));
  return out;
}

namespace {

// Policy chunks for the rows of `obs` listed in `rows` ([rows, H·da] on the CPU); pixel envs
// hand their current frames to the agent as uint8 [rows, image_bytes].
torch::Tensor act_rows(Agent& agent, VecEnv& vec, const std::vector<float>& obs, const std::vector<int64_t>& rows,
                       int64_t od, const torch::Device& device) {
  auto batch = torch::empty({int64_t(rows.size()), od});
  float* bp = batch.data_ptr<float>();
  for (size_t k = 0; k < rows.size(); ++k)
    std::copy(obs.begin() + rows[k] * od, obs.begin() + (rows[k] + 1) * od, bp + int64_t(k) * od);
  const int64_t ib = vec.image_bytes();
  if (ib == 0) return agent.act(batch.to(device)).to(torch::kCPU).contiguous();
  auto images = torch::empty({int64_t(rows.size()), ib}, torch::kUInt8);
  for (size_t k = 0; k < rows.size(); ++k) vec.env(rows[k]).write_image(images.data_ptr<uint8_t>() + int64_t(k) * ib);
  return agent.act_with_images(batch.to(device), images.to(device)).to(torch::kCPU).contiguous();
}

// Scatters compact chunk rows back to env-indexed positions.
void scatter_rows(const torch::Tensor& chunk, const std::vector<int64_t>& rows, int64_t width, std::vector<float>& out) {
  const float* cp = chunk.data_ptr<float>();
  for (size_t k = 0; k < rows.size(); ++k)
    std::copy(cp + int64_t(k) * width, cp + int64_t(k + 1) * width, out.begin() + rows[k] * width);
}

// The states of the CPU's and the device's generators, saved and restored around evaluation.
struct RandomStreamGuard {
  explicit RandomStreamGuard(const torch::Device& d) : devices(random_devices(d)) {
    for (const auto& dev : devices) {
      auto gen = at::globalContext().defaultGenerator(dev);
      std::lock_guard<std::mutex> lock(gen.mutex());
      states.push_back(gen.get_state());
    }
  }
  ~RandomStreamGuard() {
    for (size_t k = 0; k < devices.size(); ++k) {
      auto gen = at::globalContext().defaultGenerator(devices[k]);
      std::lock_guard<std::mutex> lock(gen.mutex());
      gen.set_state(states[k]);
    }
  }
  std::vector<c10::Device> devices;
  std::vector<torch::Tensor> states;
};

}  // namespace

void add_episode(ReplayBuffer& buffer, const Trace& ep) {
  const int64_t n = ep.size();
  if (n == 0) return;
  const int64_t od = int64_t(ep.obs.size()) / n, ad = int64_t(ep.act.size()) / n;
  const int64_t ib = int64_t(ep.images.size()) / n;
  if (ib != buffer.image_bytes() || int64_t(ep.next_images.size()) != n * ib)
    throw std::logic_error("replay buffer: an episode's frames do not match the buffer's image_bytes");
  for (int64_t t = 0; t < n; ++t)
    buffer.add_online(ep.obs.data() + t * od, ep.act.data() + t * ad, ep.reward[size_t(t)],
                      ep.next_obs.data() + t * od, ep.terminal[size_t(t)], ep.end[size_t(t)] || t == n - 1,
                      ib > 0 ? ep.images.data() + t * ib : nullptr, ib > 0 ? ep.next_images.data() + t * ib : nullptr);
}

EvalResult rollout_episodes(Agent& agent, const std::string& task, const RolloutOptions& opt,
                            const torch::Device& device, ReplayBuffer* record) {
  const int64_t E = opt.num_envs > 0 ? std::min(opt.num_envs, opt.episodes) : opt.episodes;
  VecEnv vec(task, E, opt.threads, opt.pixels);
  const int64_t od = vec.obs_dim(), width = opt.horizon * vec.act_dim();
  std::vector<float> obs(size_t(E * od)), actions(size_t(E * width));
  std::vector<ChunkResult> results;
  std::vector<Trace> traces;
  EvalResult r;
  double act_ms = 0;
  int64_t chunks = 0;
  // Episodes run in waves of E envs.
  for (int64_t first = 0; first < opt.episodes; first += E) {
    const int64_t n = std::min(E, opt.episodes - first);
    std::vector<char> active(size_t(E), 0), success(size_t(E), 0);
    std::vector<double> ret(size_t(E), 0), len(size_t(E), 0), progress(size_t(E), 0);
    std::vector<Trace> episode(static_cast<size_t>(E));
    for (int64_t e = 0; e < n; ++e) {
      vec.env(e).reset(opt.seed * 100003 + uint64_t(first + e), obs.data() + e * od);
      active[size_t(e)] = 1;
    }
    for (;;) {
      std::vector<int64_t> rows;
      for (int64_t e = 0; e < E; ++e)
        if (active[size_t(e)]) rows.push_back(e);
      if (rows.empty()) break;
      const auto t0 = std::chrono::steady_clock::now();
      const auto chunk = act_rows(agent, vec, obs, rows, od, device);
      act_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      ++chunks;
      scatter_rows(chunk, rows, width, actions);
      if (record)
        for (auto& t : traces) t.clear();
      vec.run_chunks(actions.data(), int(opt.horizon), 1.0, active, obs.data(), results, record ? &traces : nullptr);
      for (int64_t e : rows) {
        const auto& cr = results[size_t(e)];
        ret[size_t(e)] += cr.discounted_reward;
        len[size_t(e)] += cr.steps;
        success[size_t(e)] |= cr.success;
        r.unstable += cr.unstable;
        if (record) episode[size_t(e)].append(traces[size_t(e)]);
        if (cr.terminated || cr.truncated) {
          active[size_t(e)] = 0;
          // obs holds the episode's last observation (no auto-reset).
          progress[size_t(e)] = success[size_t(e)] ? 1.0 : vec.env(e).progress_from_obs(obs.data() + e * od);
          if (record) add_episode(*record, episode[size_t(e)]);
        }
      }
    }
    for (int64_t e = 0; e < n; ++e) {
      r.success_rate += success[size_t(e)] / double(opt.episodes);
      r.mean_return += ret[size_t(e)] / double(opt.episodes);
      r.mean_length += len[size_t(e)] / double(opt.episodes);
      r.mean_progress += progress[size_t(e)] / double(opt.episodes);
    }
  }
  r.nfe_per_action = double(agent.nfe_per_chunk()) / double(opt.horizon);
  r.ms_per_chunk = act_ms / double(std::max<int64_t>(chunks, 1));
  return r;
}

EvalResult evaluate(Agent& agent, const std::string& task, const RolloutOptions& opt, const torch::Device& device) {
  RandomStreamGuard guard(device);
  torch::manual_seed(opt.seed);
  struct Evaluating {  // on for this rollout only, also when it throws
    Agent& a;
    explicit Evaluating(Agent& x) : a(x) { a.set_evaluating(true); }
    ~Evaluating() { a.set_evaluating(false); }
  } evaluating(agent);
  return rollout_episodes(agent, task, opt, device, nullptr);
}

// ---- Collector -------------------------------------------------------------------------------

Collector::Collector(const std::string& task, int64_t num_envs, int threads, uint64_t seed, const PixelSpec& pixels)
    : vec_(task, num_envs, threads, pixels), seed_(seed) {
  obs_.resize(size_t(num_envs * vec_.obs_dim()));
  success_.assign(size_t(num_envs), 0);
  episode_.resize(size_t(num_envs));
  for (int64_t e = 0; e < num_envs; ++e) start_episode(e);
}

void Collector::start_episode(int64_t e) {
  // Collection episodes draw starts from their own seed range (evaluation uses seed·100003+e).
  vec_.env(e).reset(seed_ * 1000003 + 7919 + uint64_t(next_episode_++), obs_.data() + e * vec_.obs_dim());
  episode_[size_t(e)].clear();
  success_[size_t(e)] = 0;
}

Collector::Stats Collector::collect_chunk(Agent& agent, int64_t horizon, ReplayBuffer& buffer,
                                          const torch::Device& device, bool uniform) {
  const int64_t E = vec_.size(), od = vec_.obs_dim(), width = horizon * vec_.act_dim();
  std::vector<int64_t> rows(static_cast<size_t>(E));
  for (int64_t e = 0; e < E; ++e) rows[size_t(e)] = e;
  // Uniform actions in [−1, 1] from the run's random stream (checkpointed), or the agent's.
  const auto chunk = uniform ? (torch::rand({E, width}) * 2 - 1) : act_rows(agent, vec_, obs_, rows, od, device);
  std::vector<float> actions(size_t(E * width));
  scatter_rows(chunk, rows, width, actions);
  for (auto& t : chunk_) t.clear();
  vec_.run_chunks(actions.data(), int(horizon), 1.0, std::vector<char>(size_t(E), 1), obs_.data(), results_, &chunk_);
  Stats s;
  s.chunks = E;
  for (int64_t e = 0; e < E; ++e) {
    auto& ep = episode_[size_t(e)];
    ep.append(chunk_[size_t(e)]);
    const auto& cr = results_[size_t(e)];
    s.steps += cr.steps;
    success_[size_t(e)] |= cr.success;
    if (cr.terminated || cr.truncated) {
      add_episode(buffer, ep);
      ++s.episodes;
      s.successes += success_[size_t(e)];
      start_episode(e);
    }
  }
  return s;
}

void Collector::save(torch::serialize::OutputArchive& out) const {
  const int64_t E = vec_.size();
  out.write("counters", torch::tensor({E, next_episode_}, torch::kLong));
  out.write("obs", vector_tensor(obs_, torch::kFloat));
  out.write("success", torch::from_blob(const_cast<char*>(success_.data()), {E}, torch::kUInt8).clone());
  for (int64_t e = 0; e < E; ++e) {
    const auto st = const_cast<VecEnv&>(vec_).env(e).get_state();
    const std::string k = "env" + std::to_string(e) + "_";
    out.write(k + "state", torch::tensor(st, torch::kDouble));
    const auto& ep = episode_[size_t(e)];
    out.write(k + "obs", vector_tensor(ep.obs, torch::kFloat));
    out.write(k + "act", vector_tensor(ep.act, torch::kFloat));
    out.write(k + "next_obs", vector_tensor(ep.next_obs, torch::kFloat));
    out.write(k + "reward", vector_tensor(ep.reward, torch::kFloat));
    out.write(k + "terminal", vector_tensor(ep.terminal, torch::kUInt8));
    out.write(k + "end", vector_tensor(ep.end, torch::kUInt8));
    if (vec_.image_bytes() > 0) {
      out.write(k + "images", vector_tensor(ep.images, torch::kUInt8));
      out.write(k + "next_images", vector_tensor(ep.next_images, torch::kUInt8));
    }
  }
}

void Collector::load(torch::serialize::InputArchive& in) {
  const auto c = read_tensor(in, "counters");
  const int64_t E = vec_.size();
  if (c.numel() != 2 || c.data_ptr<int64_t>()[0] != E)
    throw std::invalid_argument("collector: the checkpoint has a different number of collection envs");
  next_episode_ = c.data_ptr<int64_t>()[1];
  obs_ = tensor_vector<float>(read_tensor(in, "obs"));
  const auto succ = read_tensor(in, "success");
  for (int64_t e = 0; e < E; ++e) success_[size_t(e)] = char(succ.data_ptr<uint8_t>()[e]);
  for (int64_t e = 0; e < E; ++e) {
    const std::string k = "env" + std::to_string(e) + "_";
    vec_.env(e).set_state(tensor_vector<double>(read_tensor(in, k + "state")));
    auto& ep = episode_[size_t(e)];
    ep.obs = tensor_vector<float>(read_tensor(in, k + "obs"));
    ep.act = tensor_vector<float>(read_tensor(in, k + "act"));
    ep.next_obs = tensor_vector<float>(read_tensor(in, k + "next_obs"));
    ep.reward = tensor_vector<float>(read_tensor(in, k + "reward"));
    ep.terminal = tensor_vector<uint8_t>(read_tensor(in, k + "terminal"));
    ep.end = tensor_vector<uint8_t>(read_tensor(in, k + "end"));
    if (const int64_t ib = vec_.image_bytes(); ib > 0) {
      ep.images = tensor_vector<uint8_t>(read_tensor(in, k + "images"));
      ep.next_images = tensor_vector<uint8_t>(read_tensor(in, k + "next_images"));
    }
    // The unfinished episode must be self-consistent (a checkpoint is input like any other).
    const size_t n = ep.reward.size(), od = size_t(vec_.obs_dim()), ad = size_t(vec_.act_dim()),
                 ib = size_t(vec_.image_bytes());
    if (ep.obs.size() != n * od || ep.next_obs.size() != n * od || ep.act.size() != n * ad ||
        ep.terminal.size() != n || ep.end.size() != n || ep.images.size() != n * ib || ep.next_images.size() != n * ib)
      throw std::invalid_argument("collector: env " + std::to_string(e) + "'s unfinished episode has inconsistent sizes");
  }
}

}  // namespace otql
