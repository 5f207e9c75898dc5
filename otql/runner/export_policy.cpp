#include "otql/runner/export_policy.h"

#include <spdlog/spdlog.h>
#include <torch/script.h>

#include <filesystem>
#include <sstream>

#include "otql/core/errors.h"
#include "otql/core/files.h"
#include "otql/core/rng_guard.h"
#include "otql/nn/critic.h"
#include "otql/nn/flow.h"
#include "otql/runner/checkpoint.h"
#include "otql/runner/train.h"

namespace fs = std::filesystem;

namespace otql {

namespace {

constexpr int64_t kFormatVersion = 1;
constexpr int64_t kExamples = 8;
constexpr int64_t kExampleSeed = 1;
// What the reloaded module may differ from the agent by: float rounding (the fused CPU
// forward of otql/nn/fast_forward.h sums in another order than LibTorch's GEMMs).
constexpr double kTolerance = 1e-5;

// A float literal TorchScript reads back to the same double.
std::string float_literal(double v) {
  auto s = fmt::format("{:.17g}", v);
  return s.find_first_of(".en") == std::string::npos ? s + ".0" : s;
}

std::string activation_call(const std::string& name, const std::string& x) {
  if (name == "gelu" || name == "relu" || name == "silu" || name == "tanh") return "torch." + name + "(" + x + ")";
  throw std::logic_error("export: unknown activation '" + name + "'");
}

// Builds the module's TorchScript source next to the buffers it reads. The networks are
// written out layer by layer (no loops over lists): the weights are buffers, so that
// `policy.to("cuda")` moves them, and `print(policy.code)` shows the computation plainly.
class ScriptBuilder {
 public:
  explicit ScriptBuilder(torch::jit::Module& m) : m_(m) {}

  void buffer(const std::string& name, const torch::Tensor& t) {
    m_.register_buffer(name, t.detach().to(torch::kCPU).clone().contiguous());
  }

  // def <name>(self, x) -> Tensor: an otql MLP, module by module of its Sequential.
  void mlp(const std::string& name, MLPImpl& mlp) {
    std::string body;
    int64_t i = 0;
    for (const auto& child : mlp.layers()->children()) {
      const std::string p = "self." + name + "_" + std::to_string(i);
      if (auto* lin = dynamic_cast<torch::nn::LinearImpl*>(child.get())) {
        buffer(name + "_" + std::to_string(i) + "_weight", lin->weight);
        buffer(name + "_" + std::to_string(i) + "_bias", lin->bias);
        body += "    x = torch.linear(x, " + p + "_weight, " + p + "_bias)\n";
      } else if (auto* ln = dynamic_cast<torch::nn::LayerNormImpl*>(child.get())) {
        const auto& o = ln->options;
        if (!o.elementwise_affine()) throw std::logic_error("export: LayerNorm without affine parameters in an MLP");
        buffer(name + "_" + std::to_string(i) + "_weight", ln->weight);
        buffer(name + "_" + std::to_string(i) + "_bias", ln->bias);
        body += "    x = torch.layer_norm(x, [" + std::to_string(o.normalized_shape().at(0)) + "], " + p + "_weight, " + p +
                "_bias, " + float_literal(o.eps()) + ")\n";
      } else if (auto* gelu = dynamic_cast<torch::nn::GELUImpl*>(child.get())) {
        if (gelu->options.approximate() != "none") throw std::logic_error("export: tanh-approximated GELU");
        body += "    x = " + activation_call("gelu", "x") + "\n";
      } else if (dynamic_cast<torch::nn::ReLUImpl*>(child.get())) {
        body += "    x = " + activation_call("relu", "x") + "\n";
      } else if (dynamic_cast<torch::nn::SiLUImpl*>(child.get())) {
        body += "    x = " + activation_call("silu", "x") + "\n";
      } else if (dynamic_cast<torch::nn::TanhImpl*>(child.get())) {
        body += "    x = " + activation_call("tanh", "x") + "\n";
      } else {
        throw std::logic_error("export: MLP layer " + child->name() + " has no TorchScript form here");
      }
      ++i;
    }
    src_ += "def " + name + "(self, x: Tensor) -> Tensor:\n" + body + "    return x\n\n";
  }

  // def field(self, t, x, c): v(t, x | c) = MLP([x, time features, c]) (otql/nn/flow.cpp).
  void field(VectorFieldImpl& f) {
    mlp("field_mlp", *f.mlp());
    std::string time = "tt";
    if (f.fourier_time()) {
      buffer("field_freqs", f.time_freqs());
      time = "torch.cat([torch.sin(tt * self.field_freqs.unsqueeze(0)), torch.cos(tt * self.field_freqs.unsqueeze(0))], 1)";
    }
    src_ += "def field(self, t: Tensor, x: Tensor, c: Tensor) -> Tensor:\n"
            "    tt = t.reshape([-1, 1])\n"
            "    return self.field_mlp(torch.cat([x, " + time + ".to(x.dtype), c], 1))\n\n";
    // Euler from t = 0 to 1 in nfe uniform steps, then the optional clip (euler_sample).
    src_ += R"(def euler(self, x: Tensor, c: Tensor) -> Tensor:
    dt = 1.0 / self.nfe
    for k in range(self.nfe):
        t = torch.full([x.size(0)], k * dt, dtype=x.dtype, device=x.device)
        x = x + dt * self.field(t, x, c)
    if self.clip:
        x = x.clamp(-self.clip_value, self.clip_value)
    return x

)";
  }

  // def critic_q(self, s, a) -> [B]: mean over the K heads of the ensemble (otql/nn/critic.cpp:
  // one baddbmm per layer, activation and LayerNorm without affine parameters between).
  void critic(CriticEnsembleImpl& q) {
    const auto& layers = q.layers();
    std::string body = "    x = torch.cat([s, a], 1)\n    x = x.unsqueeze(0).expand([" +
                       std::to_string(q.num_critics()) + ", x.size(0), x.size(1)])\n";
    for (size_t l = 0; l < layers.size(); ++l) {
      const std::string p = "critic_" + std::to_string(l);
      buffer(p + "_weight", layers[l]->weight);
      buffer(p + "_bias", layers[l]->bias);
      body += "    x = torch.baddbmm(self." + p + "_bias, x, self." + p + "_weight)\n";
      if (l + 1 < layers.size()) {
        body += "    x = " + activation_call(q.activation(), "x") + "\n";
        if (q.layer_norm()) body += "    x = torch.layer_norm(x, [x.size(-1)])\n";
      }
    }
    src_ += "def critic_q(self, s: Tensor, a: Tensor) -> Tensor:\n" + body + "    return x.squeeze(-1).mean(0)\n\n";
  }

  void add(const std::string& s) { src_ += s; }
  const std::string& source() const { return src_; }

 private:
  torch::jit::Module& m_;
  std::string src_;
};

// The input checks and the normalization every kind starts with.
const char* kPrologue = R"py(def check_inputs(self, obs: Tensor, noise: Tensor) -> None:
    assert obs.dim() == 2 and obs.size(1) == self.obs_dim, "obs: [B, {}] or [{}] expected, got {}".format(self.obs_dim, self.obs_dim, obs.shape)
    assert noise.dim() == 3 and noise.size(0) == obs.size(0) and noise.size(1) == self.num_samples and noise.size(2) == self.noise_dim, "noise: [B, {}, {}] (or [{}, {}] with obs [{}]) expected, got {}".format(self.num_samples, self.noise_dim, self.num_samples, self.noise_dim, self.obs_dim, noise.shape)
    assert obs.is_floating_point() and noise.is_floating_point(), "obs and noise: floating point expected (float32, or float64 from numpy)"

def batch_obs(self, obs: Tensor) -> Tensor:
    if obs.dim() == 1:
        obs = obs.unsqueeze(0)
    return obs.to(self.obs_mean.dtype) if obs.is_floating_point() else obs

def batch_noise(self, noise: Tensor, single: bool) -> Tensor:
    if single and noise.dim() == 2:
        noise = noise.unsqueeze(0)
    return noise.to(self.obs_mean.dtype) if noise.is_floating_point() else noise

def normalize(self, obs: Tensor) -> Tensor:
    return (obs - self.obs_mean) / self.obs_std

def act(self, obs: Tensor, seed: int) -> Tensor:
    torch.manual_seed(seed)
    single = obs.dim() == 1
    o = self.batch_obs(obs)
    noise = torch.randn([o.size(0), self.num_samples, self.noise_dim], dtype=self.obs_mean.dtype, device=obs.device)
    a = self.forward(o, noise)
    return a[0] if single else a

)py";

// forward() of each ActPath kind, as agents/agent.h states it.
std::string forward_source(const ActPath& p) {
  // A single observation [obs_dim] (with noise [num_samples, noise_dim]) gives one chunk
  // [horizon, act_dim]; float64 inputs (numpy's default) are taken as float32.
  std::string s = "def forward(self, obs: Tensor, noise: Tensor) -> Tensor:\n"
                  "    single = obs.dim() == 1\n"
                  "    obs = self.batch_obs(obs)\n"
                  "    noise = self.batch_noise(noise, single)\n"
                  "    self.check_inputs(obs, noise)\n"
                  "    B = obs.size(0)\n"
                  "    s = self.normalize(obs)\n";
  if (p.kind == "flow" && p.num_samples > 1) {
    // Candidate j of state b in row b·N + j; the best by the critic ensemble's mean.
    s += "    N = self.num_samples\n"
         "    sc = s.repeat_interleave(N, 0)\n"
         "    x = self.euler(noise.reshape([B * N, self.noise_dim]), sc)\n"
         "    q = self.critic_q(sc, x).view([B, N])\n"
         "    best = q.argmax(1) + torch.arange(B, device=obs.device) * N\n"
         "    x = x.index_select(0, best)\n";
  } else if (p.kind == "flow") {
    s += "    x = self.euler(noise.reshape([B, self.noise_dim]), s)\n";
  } else if (p.kind == "one_step") {
    s += "    x = self.actor(torch.cat([s, noise.reshape([B, self.noise_dim])], 1)).clamp(-1.0, 1.0)\n";
  } else {  // noise_flow: the noise policy's reparameterized sample, decoded by the flow
    s += "    out = self.actor(s)\n"
         "    mu = out[:, :self.noise_dim]\n"
         "    log_std = out[:, self.noise_dim:].clamp(-20.0, 2.0)\n"
         "    w = self.noise_bound * torch.tanh(mu + log_std.exp() * noise.reshape([B, self.noise_dim]))\n"
         "    x = self.euler(w, s)\n";
  }
  return s + "    x = x.reshape([B, self.horizon, self.act_dim])\n"
             "    return x[0] if single else x\n";
}

std::string doc_text(const ActPath& p, int64_t obs_dim, int64_t act_dim, int64_t horizon) {
  const int64_t D = horizon * act_dim;
  std::string noise = p.kind == "flow"       ? "the Euler start of each candidate"
                      : p.kind == "one_step" ? "the input z of the one-step policy"
                                             : "the standard normal eps of the noise policy (u = mu + sigma * eps)";
  return fmt::format(
      "otql policy ({kind}). forward(obs, noise) -> actions float32 [B, {H}, {da}] (horizon x act_dim; "
      "run open loop, step i is actions[:, i]). obs: float32 [B, {do}], raw (unnormalized) observations "
      "(one observation [{do}] gives one chunk [{H}, {da}]; float64, numpy's default, is converted); "
      "noise: float32 [B, {N}, {D}] standard normal, {noise} (num_samples x horizon*act_dim, chunk step i at "
      "columns i*act_dim..(i+1)*act_dim-1). act(obs, seed) draws the noise itself after torch.manual_seed(seed) "
      "(this reseeds torch's global generator). Normalization, {nfe} Euler steps, clipping{rank} are inside. "
      "example_obs / example_noise / example_actions: what the C++ agent gave for that noise.",
      fmt::arg("kind", p.kind), fmt::arg("H", horizon), fmt::arg("da", act_dim), fmt::arg("do", obs_dim),
      fmt::arg("N", p.num_samples), fmt::arg("D", D), fmt::arg("noise", noise),
      fmt::arg("nfe", p.kind == "one_step" ? int64_t(0) : p.nfe),
      fmt::arg("rank", p.critic ? " and the best of num_samples by the critic ensemble's mean Q" : ""));
}

std::string resolve_checkpoint(const std::string& run_dir, const std::string& name) {
  if (name.empty()) {
    if (!fs::exists(run_dir + "/checkpoints/last"))
      throw std::invalid_argument(run_dir + ": no checkpoint (checkpoints/last is missing: the run stopped before its "
                                  "first checkpoint, or this is not a run directory)");
    return last_checkpoint(run_dir);
  }
  return name.find('/') == std::string::npos ? run_dir + "/checkpoints/" + name : name;
}

double max_diff(const torch::Tensor& a, const torch::Tensor& b) {
  TORCH_CHECK(a.sizes() == b.sizes(), "export self-check: shapes ", a.sizes(), " and ", b.sizes());
  return (a - b).abs().max().item<double>();
}

}  // namespace

ExportResult export_policy(const std::string& run_dir, const std::string& checkpoint, const std::string& out) {
  const std::string config_file = run_dir + "/config.yaml";
  if (!fs::exists(config_file)) throw std::invalid_argument(run_dir + ": not a run directory (no config.yaml)");
  const std::string ckpt = resolve_checkpoint(run_dir, checkpoint);
  TrainConfig cfg = load_run_config<TrainConfig>(config_file, {});
  if (cfg.observation.pixels())
    throw ConfigError(config_file + ": obs_mode: pixels: otql export writes state-observation policies only");
  auto agent = load_run_agent(run_dir, ckpt, cfg, torch::kCPU);
  ExportResult r;
  const std::string bytes = export_agent_bytes(*agent, cfg, fs::path(ckpt).filename().string(), &r);
  if (fs::is_directory(out)) throw std::invalid_argument("--out: " + out + " is a directory");
  write_file_atomic(out, bytes);
  r.checkpoint = ckpt;
  return r;
}

std::string export_agent_bytes(Agent& agent_ref, const TrainConfig& cfg, const std::string& checkpoint,
                               ExportResult* result) {
  const std::string config_file = "agent " + cfg.agent.name;
  if (cfg.observation.pixels())
    throw ConfigError(config_file + ": obs_mode: pixels: otql export writes state-observation policies only");
  Agent* agent = &agent_ref;
  // The self-check below reseeds the CPU generator: it is put back as it was on the way out.
  KeepCpuRng keep;
  const ActPath path = agent->act_path();
  if (path.kind.empty()) throw ConfigError(config_file + ": agent.name: " + cfg.agent.name + ": act() is not described (ActPath)");
  if (path.field && !path.field->is_mlp())
    throw ConfigError(config_file + ": agent.flow.architecture: action_head: otql export writes MLP flows only");

  const auto env = make_task(cfg.task);  // load_run_agent registered a custom maze
  const int64_t obs_dim = env->observation_space().dim, act_dim = env->action_space().dim;
  const int64_t horizon = cfg.runner.horizon, noise_dim = horizon * act_dim;

  torch::jit::Module m("OtqlPolicy");
  m.register_attribute("training", c10::BoolType::get(), false);
  const auto int_attr = [&](const char* k, int64_t v) { m.register_attribute(k, c10::IntType::get(), v); };
  const auto str_attr = [&](const char* k, const std::string& v) { m.register_attribute(k, c10::StringType::get(), v); };
  int_attr("format_version", kFormatVersion);
  str_attr("agent", cfg.agent.name);
  str_attr("task", cfg.task);
  str_attr("kind", path.kind);
  str_attr("checkpoint", checkpoint);
  int_attr("obs_dim", obs_dim);
  int_attr("act_dim", act_dim);
  int_attr("horizon", horizon);
  int_attr("noise_dim", noise_dim);
  int_attr("num_samples", path.num_samples);
  int_attr("nfe", path.kind == "one_step" ? 0 : path.nfe);  // 0: one network evaluation, no Euler
  m.register_attribute("clip", c10::BoolType::get(), path.clip);
  m.register_attribute("clip_value", c10::FloatType::get(), path.clip_value);
  m.register_attribute("noise_bound", c10::FloatType::get(), path.noise_bound);
  str_attr("doc", doc_text(path, obs_dim, act_dim, horizon));

  ScriptBuilder b(m);
  b.buffer("obs_mean", path.normalizer->mean());
  b.buffer("obs_std", path.normalizer->std());
  if (path.field) b.field(*path.field);
  if (path.actor) b.mlp("actor", *path.actor);
  if (path.critic) b.critic(*path.critic);
  b.add(kPrologue);
  b.add(forward_source(path));
  m.define(b.source());

  // Examples around the data (mean ± std of the normalizer) with fixed noise, through the
  // agent's own act path; then act() itself after a known seed.
  torch::manual_seed(0);
  const auto obs = path.normalizer->mean() + path.normalizer->std() * torch::randn({kExamples, obs_dim});
  const auto noise = torch::randn({kExamples, path.num_samples, noise_dim});
  const auto actions = agent->act_from_noise(obs, noise).reshape({kExamples, horizon, act_dim});
  torch::manual_seed(kExampleSeed);
  const auto seed_actions = agent->act(obs).reshape({kExamples, horizon, act_dim});
  b.buffer("example_obs", obs);
  b.buffer("example_noise", noise);
  b.buffer("example_actions", actions);
  b.buffer("example_seed_actions", seed_actions);
  int_attr("example_seed", kExampleSeed);

  std::ostringstream bytes;
  m.save(bytes);
  // The file as a user will load it: it must give the agent's actions back.
  ExportResult r;
  {
    std::istringstream in(bytes.str());
    auto loaded = torch::jit::load(in, torch::kCPU);
    torch::NoGradGuard g;
    r.forward_diff = max_diff(loaded.forward({obs, noise}).toTensor(), actions);
    r.act_diff = max_diff(loaded.get_method("act")({obs, kExampleSeed}).toTensor(), seed_actions);
  }
  if (!(r.forward_diff <= kTolerance && r.act_diff <= kTolerance))
    throw std::runtime_error(fmt::format("export self-check: the TorchScript policy differs from the agent's act() by "
                                         "{:.3g} (forward) and {:.3g} (act), more than {:g}: nothing written",
                                         r.forward_diff, r.act_diff, kTolerance));
  r.agent = cfg.agent.name, r.kind = path.kind, r.checkpoint = checkpoint;
  r.examples = kExamples, r.bytes = int64_t(bytes.str().size());
  if (result) *result = r;
  return bytes.str();
}

int64_t export_agent_only(const std::string& run_dir, const std::string& checkpoint, const std::string& out_dir) {
  const std::string config_file = run_dir + "/config.yaml";
  if (!fs::exists(config_file)) throw std::invalid_argument(run_dir + ": not a run directory (no config.yaml)");
  if (fs::exists(out_dir)) throw std::invalid_argument("--out: " + out_dir + " exists (add --overwrite to replace it)");
  const std::string ckpt = resolve_checkpoint(run_dir, checkpoint);
  TrainConfig cfg;
  auto agent = load_run_agent(run_dir, ckpt, cfg, torch::kCPU);
  TrainState state;  // the counters (its step names the evaluation seed of `otql eval`)
  load_checkpoint(ckpt, *agent, &state);
  // Built beside out_dir and renamed into place: a kill leaves no half-written copy.
  const fs::path tmp = fs::path(out_dir).string() + ".tmp-export";
  fs::remove_all(tmp);
  fs::create_directories(tmp / "checkpoints");
  fs::copy_file(config_file, tmp / "config.yaml");
  const std::string name = fs::path(ckpt).filename().string();
  save_checkpoint((tmp / "checkpoints" / name).string(), *agent, &state);
  write_file_atomic((tmp / "checkpoints" / "last").string(), name + "\n");
  fs::rename(tmp, out_dir);
  return int64_t(fs::file_size(fs::path(out_dir) / "checkpoints" / name));
}

}  // namespace otql
