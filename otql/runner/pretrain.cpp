#include "otql/runner/pretrain.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>

#include "otql/core/errors.h"
#include "otql/core/machine.h"
#include "otql/core/run_dir.h"
#include "otql/data/dataset.h"
#include "otql/data/h5.h"
#include "otql/data/replay_buffer.h"

namespace fs = std::filesystem;

namespace otql {

namespace {

VLAEncoderConfig encoder_config(const PretrainConfig& cfg) {
  VLAEncoderConfig c = cfg.encoder;
  c.image_size = cfg.observation.image_size;
  c.cameras = int64_t(cfg.observation.cameras.size());
  return c;
}

struct Source {
  std::string path, instruction;
  int64_t obs_dim = 0, act_dim = 0;
  std::unique_ptr<ReplayBuffer> buffer;
  torch::Tensor mean, std, words;
};

}  // namespace

void validate_pretrain_config(const PretrainConfig& cfg, const std::string& file) {
  if (cfg.datasets.empty()) throw ConfigError(file + ": datasets: at least one pixel dataset is needed");
  if (!cfg.observation.pixels()) throw ConfigError(file + ": obs_mode: pretraining reads frames: set obs_mode: pixels");
  const auto ec = encoder_config(cfg);
  if (ec.image_size % ec.patch != 0)
    throw ConfigError(file + ": patch: " + std::to_string(ec.patch) + " does not divide image_size " +
                      std::to_string(ec.image_size));
  if (ec.d_model % ec.heads != 0)
    throw ConfigError(file + ": heads: " + std::to_string(ec.heads) + " does not divide d_model " +
                      std::to_string(ec.d_model));
  if (cfg.output.empty()) throw ConfigError(file + ": output: the backbone file to write");
  for (const auto& path : cfg.datasets) {
    if (!fs::exists(path)) throw H5Error(path + ": datasets: no such file (otql collect ... obs_mode=pixels)");
    const auto h = probe_dataset(path, 0, 0, true);
    if (h.image_size == 0) throw H5Error(path + ": images: the dataset has no frames (collect it with obs_mode=pixels)");
    if (h.image_size != cfg.observation.image_size || h.cameras != cfg.observation.cameras)
      throw H5Error(path + ": images: frames of " + std::to_string(h.cameras.size()) + " camera(s) at " +
                    std::to_string(h.image_size) + "x" + std::to_string(h.image_size) + "; the config asks for " +
                    std::to_string(cfg.observation.cameras.size()) + " at image_size " +
                    std::to_string(cfg.observation.image_size));
    if (h.obs_dim > cfg.encoder.state_dim || h.obs_dim > cfg.encoder.d_model)
      throw ConfigError(file + ": state_dim: " + path + " has states of " + std::to_string(h.obs_dim) +
                        " values; state_dim and d_model must be at least that");
    if (h.act_dim > cfg.act_dim)
      throw ConfigError(file + ": act_dim: " + path + " has actions of " + std::to_string(h.act_dim) + " values");
    if (h.n < cfg.horizon) throw H5Error(path + ": observations: fewer rows than one chunk (horizon)");
  }
}

Json run_pretrain(const PretrainConfig& cfg, const torch::Device& device, RunDir& run_dir) {
  const auto ec = encoder_config(cfg);
  const int64_t H = cfg.horizon, da = cfg.act_dim, d = ec.d_model, ds = ec.state_dim;
  // The data: one buffer per dataset (chunked sampling with frames), its own statistics.
  std::vector<Source> sources;
  std::vector<std::string> instructions;
  int64_t transitions = 0;
  for (const auto& path : cfg.datasets) {
    auto data = read_dataset(path, 0, 0, true);
    if (data.rewards.empty()) data.rewards.assign(size_t(data.n), 0.f), data.terminals.assign(size_t(data.n), 0);
    Source s;
    s.path = path, s.instruction = data.instruction, s.obs_dim = data.obs_dim, s.act_dim = data.act_dim;
    ReplayBufferOptions o;
    o.horizon = H, o.online_capacity = 0, o.image_bytes = cfg.observation.image_bytes();
    s.buffer = std::make_unique<ReplayBuffer>(data.obs_dim, data.act_dim, o);
    s.buffer->add_offline(data);
    std::vector<float> om, os, am, as;
    s.buffer->offline_stats(om, os, am, as);
    s.mean = torch::tensor(om).view({1, -1}).to(device), s.std = torch::tensor(os).view({1, -1}).to(device);
    instructions.push_back(data.instruction);
    transitions += data.n;
    spdlog::info("pretrain data {}: {} transitions, instruction \"{}\"", path, data.n, data.instruction);
    sources.push_back(std::move(s));
  }
  const auto vocab = Vocabulary::from_sentences(instructions);
  for (auto& s : sources)
    s.words = torch::tensor(vocab.encode(s.instruction, ec.max_words), torch::kLong).view({1, -1}).to(device);

  VLAEncoder encoder(ec, vocab.size());
  ActionHeadConfig hc = cfg.head;
  hc.backbone.clear(), hc.token_dim = d;
  ActionHead head(H, da, (ec.tokens() + 1) * d, hc, "head");
  encoder->to(device), head->to(device);
  std::vector<torch::Tensor> params = encoder->parameters();
  for (auto& p : head->parameters()) params.push_back(p);
  torch::optim::Adam opt(params, torch::optim::AdamOptions(cfg.lr));

  const int64_t K = int64_t(sources.size()), per = std::max<int64_t>(1, cfg.batch / K);
  double acc = 0, last_loss = 0;
  int64_t acc_n = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int64_t step = 1; step <= cfg.steps; ++step) {
    std::vector<torch::Tensor> imgs, states, words, acts, valid;
    for (auto& s : sources) {
      auto b = s.buffer->sample(per, device);
      imgs.push_back(b.images);
      auto st = (b.obs - s.mean) / s.std;
      states.push_back(torch::cat({st, torch::zeros({per, ds - s.obs_dim}, st.options())}, 1));
      words.push_back(s.words.expand({per, ec.max_words}));
      auto a = b.actions.view({per, H, s.act_dim});
      acts.push_back(torch::cat({a, torch::zeros({per, H, da - s.act_dim}, a.options())}, 2).reshape({per, H * da}));
      valid.push_back(b.valid);
    }
    auto state = torch::cat(states), a = torch::cat(acts), mask = torch::cat(valid);
    auto img = random_shift(frames_to_float(torch::cat(imgs), ec.cameras, ec.image_size), cfg.augment_pad);
    auto prefix = encoder->forward(img, torch::cat(words), state);
    const int64_t B = state.size(0);
    auto raw = torch::zeros({B, 1, d}, state.options());
    raw.narrow(2, 0, ds).copy_(state.unsqueeze(1));  // ds ≤ d (validated)
    auto cond = torch::cat({prefix, raw}, 1).reshape({B, -1});
    auto z = torch::randn_like(a), t = torch::rand({B}, a.options());
    auto xt = t.view({-1, 1}) * a + (1 - t.view({-1, 1})) * z;
    auto err = (head->forward(t, xt, cond) - (a - z)).pow(2).view({B, H, da}).mean(2);  // [B, H]
    auto loss = (err * mask).sum() / mask.sum().clamp_min(1);
    opt.zero_grad();
    loss.backward();
    opt.step();
    last_loss = loss.item<double>();
    if (!std::isfinite(last_loss)) throw NumericalError("pretrain: the CFM loss is " + std::to_string(last_loss) +
                                                        " at step " + std::to_string(step));
    acc += last_loss, ++acc_n;
    if (step % cfg.log_every == 0 || step == cfg.steps) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      run_dir.log_metrics(step, {{"cfm_loss", acc / double(acc_n)}, {"steps_per_s", double(step) / el}});
      spdlog::info("pretrain step {}/{}: cfm loss {:.4f}, {:.1f} steps/s", step, cfg.steps, acc / double(acc_n),
                   double(step) / el);
      last_loss = acc / double(acc_n);
      acc = 0, acc_n = 0;
    }
  }
  const double train_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (auto dir = fs::path(cfg.output).parent_path(); !dir.empty()) fs::create_directories(dir);
  encoder->eval();
  save_vla_backbone(cfg.output, encoder, vocab);
  spdlog::info("wrote the backbone {} ({} tokens of {}, vocabulary of {} words) after {} steps in {:.0f} s", cfg.output,
               ec.tokens(), d, vocab.words().size(), cfg.steps, train_s);
  Json summary = Json::object();
  summary.set("output", cfg.output);
  summary.set("checksum", file_checksum(cfg.output));
  summary.set("steps", cfg.steps);
  summary.set("final_cfm_loss", last_loss);
  summary.set("transitions", transitions);
  summary.set("datasets", int64_t(sources.size()));
  summary.set("vocabulary", int64_t(vocab.words().size()));
  summary.set("tokens", ec.tokens());
  summary.set("train_s", train_s);
  summary.set("steps_per_s", double(cfg.steps) / std::max(train_s, 1e-9));
  summary.set("machine", machine_info());
  run_dir.write_summary(summary);
  return summary;
}

}  // namespace otql
