// `otql bench update | act | env`: speed of training updates, of action-chunk inference and of
// environment stepping, each measured side by side with its reference in the same run (a plain
// GEMM of the same sizes, QC's inference setting, inference alone; for update and act also a
// PyTorch implementation of the same networks and computation, otql/cli/bench_peer.h). One file
// for the three (each torch TU costs ~15 s of the clean-build budget).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <map>
#include <memory>
#include <random>
#include <sstream>

#include "agents/agent.h"
#include "envs/pointmaze/pointmaze_env.h"
#include "envs/registry.h"
#include "envs/vec_env.h"
#include "otql/cli/bench_peer.h"
#include "otql/cli/bench_configs.h"
#include "otql/cli/bench_report.h"
#include "otql/core/files.h"
#include "otql/core/machine.h"
#include "otql/core/process_setup.h"
#include "otql/core/profile.h"
#include "otql/core/tensor_trace.h"
#include "otql/nn/fast_forward.h"

namespace otql::cli {

namespace {

using Clock = BenchClock;

// A synthetic chunk batch of the given shape (the update's cost does not depend on values).
ChunkBatch synthetic_batch(int64_t B, int64_t od, int64_t ad, int64_t H, const torch::Device& dev) {
  ChunkBatch b;
  b.obs = torch::randn({B, od}, dev);
  b.next_obs = torch::randn({B, od}, dev);
  b.actions = torch::rand({B, H * ad}, dev) * 2 - 1;
  b.reward = -torch::ones({B}, dev);
  b.discount = torch::full({B}, std::pow(0.99, double(H)), dev);
  b.bootstrap = torch::ones({B}, dev);
  b.valid = torch::ones({B, H}, dev);
  b.is_online = torch::zeros({B}, torch::TensorOptions(dev).dtype(torch::kBool));
  return b;
}

AgentContext context(int64_t od, int64_t ad, int64_t H, const torch::Device& dev) {
  AgentContext ctx;
  ctx.obs_dim = od, ctx.act_dim = ad, ctx.horizon = H, ctx.device = dev;
  return ctx;
}

// GFLOP/s of a plain [m, k] × [k, n] GEMM, best of a few timed repeats.
double gemm_gflops(int64_t m, int64_t k, int64_t n, const torch::Device& dev) {
  auto a = torch::randn({m, k}, dev), b = torch::randn({k, n}, dev);
  auto c = torch::mm(a, b);
  double best = 1e9;
  for (int r = 0; r < 5; ++r) {
    const int reps = 20;
    const auto t0 = Clock::now();
    for (int i = 0; i < reps; ++i) c = torch::mm(a, b);
    if (dev.is_cuda()) c.cpu();
    best = std::min(best, seconds_since(t0) / reps);
  }
  return 2.0 * double(m * k * n) / best / 1e9;
}

// The same GEMM through otql's packed tiles (otql/nn/fast_forward.h: one k→n layer, no
// activation) on row blocks over the intra-op threads, best of a few repeats: the other rate
// this CPU reaches when OpenBLAS runs a narrower kernel than the CPU has (this machine's
// OPENBLAS_CORETYPE=Haswell on an AVX-512 part). 0 off the CPU.
double fast_gemm_gflops(int64_t m, int64_t k, int64_t n, const torch::Device& dev) {
  if (!dev.is_cpu()) return 0;
  FastLayer L;
  L.in = k, L.out = n;
  std::mt19937 rng(3);
  std::normal_distribution<float> g(0.f, 0.05f);
  L.w.resize(size_t(k * n)), L.b.assign(size_t(n), 0.f);
  for (auto& w : L.w) w = g(rng);
  const auto mlp = FastMLP::from_layers({L});
  std::vector<float> x(size_t(m * k)), y(size_t(m * n));
  for (auto& v : x) v = g(rng);
  const int64_t blocks = std::max<int64_t>(1, std::min<int64_t>(at::get_num_threads(), m / 16));
  const int64_t per = (m + blocks - 1) / blocks;
  std::vector<std::vector<float>> scratch(static_cast<size_t>(blocks));
  const auto once = [&] {
    at::parallel_for(0, blocks, 1, [&](int64_t b0, int64_t b1) {
      for (int64_t b = b0; b < b1; ++b) {
        const int64_t lo = b * per, hi = std::min(m, lo + per);
        if (lo < hi) mlp.forward(x.data() + lo * k, hi - lo, y.data() + lo * n, scratch[size_t(b)]);
      }
    });
  };
  once();
  double best = 1e9;
  for (int r = 0; r < 5; ++r) {
    const int reps = 20;
    const auto t0 = Clock::now();
    for (int i = 0; i < reps; ++i) once();
    best = std::min(best, seconds_since(t0) / reps);
  }
  return 2.0 * double(m * k * n) / best / 1e9;
}

void sync(const torch::Device& dev, const torch::Tensor& t) {
  if (dev.is_cuda()) t.cpu();
}

// The peers run on the CPU: a CUDA bench is compared with nothing (and does not need them).
bool peers_apply(const PeerConfig& p, const torch::Device& dev) { return p.enabled && dev.is_cpu(); }

// Logs the peer side's machine line once per run and keeps it for the report's settings.
void note_peer_machine(const Json& result, Json& settings) {
  if (settings.get("peer_machine")) return;
  if (const auto* m = result.get("machine")) {
    if (const auto* line = m->get("line")) spdlog::info("peer machine: {}", line->string());
    settings.set("peer_machine", *m);
  }
}

// A peer row as it joins an otql row: the peer's own fields (impl, threads, calls or steps,
// times, valid, checks) and otql's speed-up over it (peer time / otql time).
Json peer_entry(const Json& peer, double peer_time, double otql_time) {
  Json e = peer;
  e.set("speedup", peer_time > 0 && otql_time > 0 ? Json(peer_time / otql_time) : Json());
  return e;
}

// ---- bench update ------------------------------------------------------------------------
struct UpdateArgs {
  RunArgs run;
  std::string agent;
} g_update;

// Writes the update peer's folder (scripts/peers/torch_update.py reads it) and returns its
// manifest: the agent's networks before ("before.") and after ("after.", with the gradients
// the update left in .grad) one update on `batch`, the batch, and that update's random draws
// and intermediate results ("trace.", otql/core/tensor_trace.h) and metrics.
std::string export_update(const std::string& dir, const UpdateBenchConfig& cfg, Agent& agent, const ChunkBatch& batch) {
  PeerExport ex(dir);
  write_file_atomic(dir + "/agent.yaml", agent_yaml(cfg.agent));
  ex.module("before.", agent.model());
  for (const auto& [name, t] : std::vector<std::pair<std::string, torch::Tensor>>{
           {"obs", batch.obs}, {"next_obs", batch.next_obs}, {"actions", batch.actions}, {"reward", batch.reward},
           {"discount", batch.discount}, {"bootstrap", batch.bootstrap}, {"valid", batch.valid}})
    ex.tensor("batch." + name, t);
  Metrics metrics;
  {
    TensorTrace trace;
    metrics = agent.update(batch);
    for (const auto& [name, t] : trace.entries()) ex.tensor("trace." + name, t);
  }
  ex.module("after.", agent.model(), /*grads=*/true);
  Json m = Json::object();
  for (const auto& [k, v] : metrics) m.set(k, v);
  auto& s = ex.settings();
  s.set("kind", "update");
  s.set("metrics", m);
  s.set("warmup", cfg.warmup);
  s.set("steps", cfg.steps);
  s.set("batch", cfg.batch);
  return ex.finish();
}

int run_update() {
  auto overrides = g_update.run.overrides;
  if (!g_update.agent.empty()) overrides.insert(overrides.begin(), "agent.name=" + g_update.agent);
  Bench<UpdateBenchConfig> bench(g_update.run, "bench-update", overrides, [](const UpdateBenchConfig& c) {
    if (c.runtime.device == "cpu") require_peer_python(c.peers, g_update.run.config);
  });
  const auto& cfg = bench.cfg;
  const auto& dev = bench.device;
  const bool peers = peers_apply(cfg.peers, dev);
  auto& table = bench.report.table();
  table << "agent " << cfg.agent.name << ", batch " << cfg.batch << ", chunk " << cfg.horizon << "x" << cfg.act_dim
        << "\n threads  steps/s  ms/step  GFLOP/step  GFLOP/s  GEMM GFLOP/s  ratio  fast GEMM  ratio   phases (ms/step, share)\n";
  std::ostringstream peer_table;
  Json settings = Json::object();
  double sps1 = 0;
  for (int64_t T : cfg.thread_counts) {
    configure_threads(int(T), int(cfg.runtime.blas_threads));
    torch::manual_seed(uint64_t(cfg.runtime.seed));
    auto agent = find_agent(cfg.agent.name).make(*cfg.agent.params, context(cfg.obs_dim, cfg.act_dim, cfg.horizon, dev));
    auto batch = synthetic_batch(cfg.batch, cfg.obs_dim, cfg.act_dim, cfg.horizon, dev);
    // The peer's material: the starting networks, the batch, one update with its random draws
    // recorded, and the networks and gradients after it. That update is the first warm-up step.
    std::string manifest;
    int64_t warmup = cfg.warmup;
    if (peers) {
      manifest = export_update(bench.report.dir().file("peers/update-t" + std::to_string(T)), cfg, *agent, batch);
      warmup = std::max<int64_t>(0, warmup - 1);
    }
    for (int64_t k = 0; k < warmup; ++k) agent->update(batch);
    PhaseTimer timer;
    const auto t0 = Clock::now();
    for (int64_t k = 0; k < cfg.steps; ++k) agent->update(batch);
    sync(dev, batch.obs);
    const double step_s = seconds_since(t0) / double(cfg.steps);
    double macs = 0;
    const auto by_phase = agent->update_macs(cfg.batch);
    for (const auto& kv : by_phase) macs += kv.second;
    const double gflop = 2.0 * macs / 1e9;
    const int64_t n_samples = std::max<int64_t>(1, cfg.batch * 5);  // rows of the widest GEMMs (B·N)
    const double gemm = gemm_gflops(n_samples, cfg.gemm_width, cfg.gemm_width, dev);
    const double fast_gemm = fast_gemm_gflops(n_samples, cfg.gemm_width, cfg.gemm_width, dev);
    const double best_gemm = std::max(gemm, fast_gemm);
    Json row = Json::object();
    row.set("agent", cfg.agent.name);
    row.set("threads", T);
    row.set("batch", cfg.batch);
    row.set("steps_per_s", 1.0 / step_s);
    row.set("ms_per_step", 1e3 * step_s);
    Json phases = Json::object();
    std::ostringstream ph;
    for (const auto& [name, s] : timer.totals()) {
      const double ms = 1e3 * s / double(cfg.steps);
      Json p = Json::object();
      p.set("ms", ms);
      p.set("share", ms / (1e3 * step_s));
      for (const auto& kv : by_phase)
        if (kv.first == name) p.set("gflop", 2.0 * kv.second / 1e9), p.set("gflops", 2.0 * kv.second / 1e9 / (ms / 1e3));
      phases.set(name, p);
      ph << " " << name << " " << fmt::format("{:.2f} ({:.0f}%)", ms, 100 * ms / (1e3 * step_s));
    }
    row.set("phases", phases);
    row.set("gemm_gflops", gemm);
    row.set("fast_gemm_gflops", fast_gemm);
    row.set("gemm_shape", fmt::format("{}x{}x{}", n_samples, cfg.gemm_width, cfg.gemm_width));
    if (macs > 0) {
      row.set("gflop_per_step", gflop);
      row.set("gflops", gflop / step_s);
      row.set("fraction_of_gemm", gflop / step_s / gemm);
      row.set("fraction_of_best_gemm", gflop / step_s / best_gemm);  // the faster of the two references
    }
    if (T == cfg.thread_counts.front()) sps1 = 1.0 / step_s;
    row.set("speedup_vs_first", (1.0 / step_s) / sps1);
    row.set("usable_cores", usable_cores());
    if (peers) {
      const auto result = run_peer(cfg.peers, "torch_update.py", manifest, int(T),
                                   bench.report.dir().file("peers/update-t" + std::to_string(T) + "/result.json"));
      note_peer_machine(result, settings);
      Json list = Json::array();
      if (result.get("supported") && result.get("supported")->boolean()) {
        for (const auto& p : result.get("rows")->items()) {
          const double ms = p.get("ms_per_step")->number();
          list.push(peer_entry(p, ms, 1e3 * step_s));
          const bool ok = p.get("valid")->boolean();
          peer_table << fmt::format(" {:7d}  {:18s}  {:7d}  {:10.2f}  {:9.2f}  {:8.2f}x  {}\n", T, p.get("impl")->string(),
                                    int64_t(p.get("threads")->number()), 1e3 * step_s, ms, ms / (1e3 * step_s),
                                    ok ? "agree" : "INVALID (outputs differ)");
        }
      } else {
        peer_table << fmt::format(" {:7d}  no peer: {}\n", T, result.get("reason") ? result.get("reason")->string() : "?");
      }
      row.set("peers", list);
    }
    bench.report.add(row);
    table << fmt::format(" {:7d}  {:7.1f}  {:7.2f}  {:10.3f}  {:7.1f}  {:12.1f}  {:5.2f}  {:9.1f}  {:5.2f} ", T, 1.0 / step_s,
                         1e3 * step_s, gflop, macs > 0 ? gflop / step_s : 0.0, gemm, macs > 0 ? gflop / step_s / gemm : 0.0,
                         fast_gemm, macs > 0 && fast_gemm > 0 ? gflop / step_s / fast_gemm : 0.0)
          << ph.str() << "\n";
  }
  if (peers)
    table << "PyTorch peer (same networks, batch and update; otql threads = peer threads)\n"
          << " threads  impl                peer T  otql ms/step  peer ms/step  speed-up  check\n"
          << peer_table.str();
  return bench.report.finish(settings);
}

// ---- bench act ---------------------------------------------------------------------------
RunArgs g_act;
constexpr int64_t kActWarmup = 3;  // untimed calls before each timing (both sides)

int run_act() {
  Bench<ActBenchConfig> bench(g_act, "bench-act", g_act.overrides, [](const ActBenchConfig& c) {
    if (c.runtime.device == "cpu") require_peer_python(c.peers, g_act.config);
  });
  const auto& cfg = bench.cfg;
  const auto& dev = bench.device;
  const bool vla = !cfg.vla.backbone.empty();
  const bool peers = !vla && peers_apply(cfg.peers, dev);
  const int64_t D = cfg.horizon * cfg.act_dim;
  std::shared_ptr<const VLABackbone> backbone;
  if (vla) backbone = std::make_shared<const VLABackbone>(cfg.vla.backbone, VLAExpect{cfg.vla_image_size, cfg.vla_cameras, cfg.obs_dim});
  if (vla) backbone->set_fused(cfg.vla_fused_backbone);
  auto& table = bench.report.table();
  table << "agent " << cfg.agent.name << " (best of N over Euler samples)";
  if (vla)
    table << " behind the frozen backbone " << cfg.vla.backbone << " (" << backbone->tokens() << " tokens of "
          << backbone->token_dim() << "; frames " << cfg.vla_cameras << "x" << cfg.vla_image_size << "^2; "
          << (backbone->fused() ? "fused" : "LibTorch") << " backbone forward)";
  if (peers) table << "; PyTorch peers at the same thread count: eager and torch.jit.freeze(torch.jit.script(...))";
  table << "\n  T  nfe    n  batch  calls  median ms  p99 ms  chunks/s";
  if (peers) table << "  eager ms  x eager  TS ms   x TS   check";
  table << "\n";
  Json settings = Json::object();
  const auto thread_counts = cfg.thread_counts.empty() ? std::vector<int64_t>{cfg.runtime.threads} : cfg.thread_counts;
  for (int64_t requested : thread_counts) {
    const int T = configure_threads(int(requested), int(cfg.runtime.blas_threads));
    for (int64_t nfe : cfg.nfes)
      for (int64_t n : cfg.samples) {
        // The agent's settings with this NFE and N (keys of its schema: flow.nfe, num_samples).
        auto overrides = g_act.overrides;
        overrides.push_back("agent.flow.nfe=" + std::to_string(nfe));
        overrides.push_back("agent.num_samples=" + std::to_string(n));
        const auto setting = load_config<ActBenchConfig>(g_act.config, overrides);
        torch::manual_seed(uint64_t(cfg.runtime.seed));
        std::unique_ptr<Agent> agent;
        if (vla) {
          auto ctx = context(cfg.obs_dim, cfg.act_dim, cfg.horizon, dev);
          ctx.obs_mean.assign(size_t(cfg.obs_dim), 0.f), ctx.obs_std.assign(size_t(cfg.obs_dim), 1.f);
          auto fctx = context(vla_feature_dim(*backbone), cfg.act_dim, cfg.horizon, dev);
          fctx.obs_mean.assign(size_t(fctx.obs_dim), 0.f), fctx.obs_std.assign(size_t(fctx.obs_dim), 1.f);
          // Any instruction: the backbone's cost does not depend on the words (max_words tokens always).
          agent = std::make_unique<VLAAgent>(find_agent(cfg.agent.name).make(*setting.agent.params, fctx), backbone, ctx,
                                             cfg.vla, "open the microwave door");
        } else {
          agent = find_agent(cfg.agent.name).make(*setting.agent.params, context(cfg.obs_dim, cfg.act_dim, cfg.horizon, dev));
        }
        const std::string tag = fmt::format("t{}-nfe{}-n{}", T, nfe, n);
        std::unique_ptr<PeerExport> ex;
        if (peers) {
          ex = std::make_unique<PeerExport>(bench.report.dir().file("peers/act-" + tag));
          write_file_atomic(ex->dir() + "/agent.yaml", agent_yaml(setting.agent));
          ex->module("model.", agent->model());
        }
        std::vector<Json> rows;
        Json batches = Json::array();
        for (int64_t batch : cfg.batches) {
          auto obs = torch::randn({batch, cfg.obs_dim}, dev);
          const auto frames = torch::randint(0, 256, {batch, cfg.vla_cameras * cfg.vla_image_size * cfg.vla_image_size * 3},
                                             torch::TensorOptions().dtype(torch::kUInt8).device(dev));
          const auto ms = time_ms([&] { sync(dev, vla ? agent->act_with_images(obs, frames) : agent->act(obs)); },
                                  kActWarmup, cfg.min_repeats, cfg.max_repeats, cfg.seconds_per_setting);
          const double med = quantile(ms, 0.5), p99 = quantile(ms, 0.99);
          Json row = Json::object();
          row.set("threads", int64_t(T));
          row.set("usable_cores", usable_cores());
          row.set("nfe", nfe);
          row.set("n", n);
          row.set("batch", batch);
          row.set("latency_ms_median", med);
          row.set("latency_ms_p99", p99);
          row.set("chunks_per_s", double(batch) / (med / 1e3));
          row.set("calls", int64_t(ms.size()));
          row.set("repeats", int64_t(ms.size()));
          rows.push_back(row);
          if (ex) {
            // The chunks of one call for known noise: act() draws its B·N × D noise first
            // from the default generator (best_of_n, FastBestOfN::sample), so re-seeding before
            // a draw and before the call hands both the same numbers.
            const uint64_t seed = uint64_t(cfg.runtime.seed) + 1000 + uint64_t(batch);
            torch::manual_seed(seed);
            const auto z = torch::randn({batch * n, D});
            torch::manual_seed(seed);
            const auto chunks = agent->act(obs).to(torch::kCPU);
            const std::string b = "b" + std::to_string(batch);
            ex->tensor("obs." + b, obs);
            ex->tensor("noise." + b, z);
            ex->tensor("chunks." + b, chunks);
            Json e = Json::object();
            e.set("batch", batch);
            e.set("obs", "obs." + b);
            e.set("noise", "noise." + b);
            e.set("chunks", "chunks." + b);
            batches.push(e);
          }
        }
        // The peers of this (NFE, N) right after otql's timing of it, at the same thread count.
        Json result;
        if (ex) {
          auto& st = ex->settings();
          st.set("kind", "act");
          st.set("nfe", nfe);
          st.set("n", n);
          st.set("warmup", kActWarmup);
          st.set("min_repeats", cfg.min_repeats);
          st.set("max_repeats", cfg.max_repeats);
          st.set("seconds", cfg.seconds_per_setting);
          st.set("batches", batches);
          result = run_peer(cfg.peers, "torch_act.py", ex->finish(), T, ex->dir() + "/result.json");
          note_peer_machine(result, settings);
        }
        for (auto& row : rows) {
          const int64_t batch = int64_t(row.get("batch")->number());
          const double med = row.get("latency_ms_median")->number();
          std::string peer_cols;
          if (ex) {
            Json list = Json::array();
            bool all_ok = true;
            std::map<std::string, double> peer_ms;
            if (result.get("supported") && result.get("supported")->boolean())
              for (const auto& p : result.get("rows")->items()) {
                if (int64_t(p.get("batch")->number()) != batch) continue;
                const double pm = p.get("latency_ms_median")->number();
                list.push(peer_entry(p, pm, med));
                all_ok = all_ok && p.get("valid")->boolean();
                peer_ms[p.get("impl")->string()] = pm;
                row.set("speedup_vs_" + p.get("impl")->string(), pm / med);
              }
            row.set("peers", list);
            row.set("peers_valid", list.size() > 0 && all_ok);
            const auto col = [&](const char* impl) {
              const auto it = peer_ms.find(impl);
              return it == peer_ms.end() ? std::string("        -        -")
                                         : fmt::format("  {:8.3f}  {:6.2f}x", it->second, it->second / med);
            };
            peer_cols = list.size() == 0 ? std::string("  no peer: ") + (result.get("reason") ? result.get("reason")->string() : "?")
                                         : col("torch_eager") + col("torchscript_frozen") +
                                               (all_ok ? "  agree" : "  INVALID (chunks differ)");
          }
          bench.report.add(row);
          table << fmt::format("  {}  {:3d}  {:3d}  {:5d}  {:5d}  {:9.3f}  {:6.3f}  {:8.0f}", T, nfe, n, batch,
                               int64_t(row.get("calls")->number()), med, row.get("latency_ms_p99")->number(),
                               double(batch) / (med / 1e3))
                << peer_cols << "\n";
        }
      }
  }
  return bench.report.finish(settings);
}

// ---- bench env ---------------------------------------------------------------------------
struct EnvArgs {
  RunArgs run;
  std::string task;
} g_env;

// Applies contact_free_shortcut to a point-maze env; false for a task without the shortcut.
bool set_shortcut(Env& env, bool on) {
  auto* maze = dynamic_cast<pointmaze::PointMazeEnv*>(&env);
  if (maze) maze->set_skip_contact_free(on);
  return maze != nullptr;
}

// Fraction of control steps that took the shortcut, for envs that have it (else null).
Json skipped_fraction(const std::vector<Env*>& envs, int64_t steps) {
  int64_t skipped = 0;
  for (auto* e : envs) {
    auto* maze = dynamic_cast<pointmaze::PointMazeEnv*>(e);
    if (!maze) return Json();
    skipped += maze->skipped_steps();
  }
  return steps > 0 ? Json(double(skipped) / double(steps)) : Json();
}

int run_env() {
  auto overrides = g_env.run.overrides;
  if (!g_env.task.empty()) overrides.insert(overrides.begin(), "task=" + g_env.task);
  Bench<EnvBenchConfig> bench(g_env.run, "bench-env", overrides, [](const EnvBenchConfig& c) {
    make_task(c.task);  // unknown task: no run dir
    validate_observation(c.observation, c.task, g_env.run.config);
  });
  const auto& cfg = bench.cfg;
  const auto& dev = bench.device;
  auto& table = bench.report.table();
  std::mt19937 rng(uint32_t(cfg.runtime.seed));
  std::uniform_real_distribution<float> u(-1.f, 1.f);

  // Single env, random actions.
  {
    auto env = make_task(cfg.task);
    if (!set_shortcut(*env, cfg.contact_free_shortcut) && !cfg.contact_free_shortcut)
      spdlog::info("{} has no contact-free shortcut: contact_free_shortcut=false changes nothing", cfg.task);
    if (cfg.observation.pixels()) env->enable_pixels(int(cfg.observation.image_size), cfg.observation.cameras);
    std::vector<float> obs(size_t(env->observation_space().dim)), act(size_t(env->action_space().dim));
    env->reset(0, obs.data());
    uint64_t episode = 0;
    const auto t0 = Clock::now();
    for (int64_t k = 0; k < cfg.single_steps; ++k) {
      for (auto& a : act) a = u(rng);
      const auto r = env->step(act.data(), obs.data());
      if (r.terminated || r.truncated) env->reset(++episode, obs.data());
    }
    const double sps = double(cfg.single_steps) / seconds_since(t0);
    Json row = Json::object();
    row.set("setting", "single env, random actions");
    row.set("obs_mode", cfg.observation.obs_mode);
    row.set("envs", int64_t(1));
    row.set("threads", int64_t(1));
    row.set("env_steps_per_s", sps);
    row.set("contact_free_shortcut", cfg.contact_free_shortcut);
    row.set("shortcut_fraction", skipped_fraction({env.get()}, cfg.single_steps));
    bench.report.add(row);
    table << fmt::format("  single env, random actions                 {:10.0f} steps/s\n", sps);
    if (const auto f = skipped_fraction({env.get()}, cfg.single_steps); f.kind() == Json::Kind::Number)
      table << fmt::format("  contact-free shortcut {} ({:.0f} % of the single env's steps skipped mj_step)\n",
                           cfg.contact_free_shortcut ? "on" : "off", 100 * f.number());
  }
  // E envs in lockstep: random actions, inference alone, and both.
  const int64_t E = cfg.num_envs, H = cfg.horizon;
  for (int64_t T : cfg.thread_counts) {
    configure_threads(int(T), int(cfg.runtime.blas_threads));
    VecEnv vec(cfg.task, E, int(T), cfg.observation.spec());
    std::vector<Env*> envs;
    for (int64_t e = 0; e < E; ++e) envs.push_back(&vec.env(e)), set_shortcut(vec.env(e), cfg.contact_free_shortcut);
    const int64_t od = vec.obs_dim(), width = H * vec.act_dim();
    torch::manual_seed(uint64_t(cfg.runtime.seed));
    auto agent = find_agent(cfg.agent.name).make(*cfg.agent.params, context(od, vec.act_dim(), H, dev));
    std::vector<float> obs(size_t(E * od)), actions(size_t(E * width));
    std::vector<char> active(size_t(E), 1);
    std::vector<ChunkResult> res;
    uint64_t episode = 0;
    for (int64_t e = 0; e < E; ++e) vec.env(e).reset(episode++, obs.data() + e * od);
    const auto reset_done = [&] {
      for (int64_t e = 0; e < E; ++e)
        if (res[size_t(e)].terminated || res[size_t(e)].truncated) vec.env(e).reset(episode++, obs.data() + e * od);
    };
    int64_t steps = 0;
    auto t0 = Clock::now();
    for (int64_t c = 0; c < cfg.chunks; ++c) {
      for (auto& a : actions) a = u(rng);
      vec.run_chunks(actions.data(), int(H), 1.0, active, obs.data(), res);
      for (const auto& r : res) steps += r.steps;
      reset_done();
    }
    const double env_only = double(steps) / seconds_since(t0);
    const Json env_only_shortcut = skipped_fraction(envs, steps);
    // Inference alone: the policy on E observations per chunk.
    auto obs_t = torch::randn({E, od}, dev);
    t0 = Clock::now();
    for (int64_t c = 0; c < cfg.chunks; ++c) sync(dev, agent->act(obs_t));
    const double infer_only = double(E * H * cfg.chunks) / seconds_since(t0);
    // Both: the evaluation loop.
    steps = 0;
    t0 = Clock::now();
    for (int64_t c = 0; c < cfg.chunks; ++c) {
      auto batch = torch::from_blob(obs.data(), {E, od}, torch::kFloat).to(dev);
      auto chunk = agent->act(batch).to(torch::kCPU).contiguous();
      std::copy(chunk.data_ptr<float>(), chunk.data_ptr<float>() + E * width, actions.begin());
      vec.run_chunks(actions.data(), int(H), 1.0, active, obs.data(), res);
      for (const auto& r : res) steps += r.steps;
      reset_done();
    }
    const double both = double(steps) / seconds_since(t0);
    for (const auto& [name, v] : std::vector<std::pair<std::string, double>>{
             {"vectorized, random actions", env_only}, {"inference alone", infer_only}, {"vectorized + inference", both}}) {
      Json row = Json::object();
      row.set("setting", name);
      row.set("obs_mode", cfg.observation.obs_mode);
      row.set("envs", E);
      row.set("threads", T);
      row.set("env_steps_per_s", v);
      row.set("contact_free_shortcut", cfg.contact_free_shortcut);
      if (name == "vectorized, random actions") row.set("shortcut_fraction", env_only_shortcut);
      if (name == "vectorized + inference") row.set("fraction_of_inference_alone", both / infer_only);
      bench.report.add(row);
      table << fmt::format("  E={:3d} T={} {:32s} {:10.0f} steps/s\n", E, T, name, v);
    }
    table << fmt::format("  E={:3d} T={} with inference / inference alone = {:.2f}\n", E, T, both / infer_only);
  }
  return bench.report.finish();
}

}  // namespace

void register_bench_rl(CLI::App* bench, std::function<int()>& action) {
  auto* up = bench->add_subcommand("update", "gradient steps/s with a per-phase breakdown and FLOP counts vs GEMM");
  add_run_options(up, g_update.run, "bench-update");
  up->add_option("--agent", g_update.agent, "agent name (sets agent.name)");
  up->callback([&action] { action = run_update; });
  auto* act = bench->add_subcommand("act", "action-chunk latency and throughput over NFE x N x batch");
  add_run_options(act, g_act, "bench-act");
  act->callback([&action] { action = run_act; });
  auto* env = bench->add_subcommand("env", "env steps/s: single, vectorized, with and without inference");
  add_run_options(env, g_env.run, "bench-env");
  env->add_option("--task", g_env.task, "task name (sets task)");
  env->callback([&action] { action = run_env; });
}

}  // namespace otql::cli
