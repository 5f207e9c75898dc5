// `otql bench update | act | env`: speed of training updates, of action-chunk inference and of
// environment stepping, each measured side by side with its reference in the same run (a plain
// GEMM of the same sizes, QC's inference setting, inference alone). One file for the three
// (each torch TU costs ~15 s of the clean-build budget).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <random>
#include <sstream>

#include "agents/agent.h"
#include "envs/registry.h"
#include "envs/vec_env.h"
#include "otql/cli/bench_configs.h"
#include "otql/cli/bench_report.h"
#include "otql/core/profile.h"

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

void sync(const torch::Device& dev, const torch::Tensor& t) {
  if (dev.is_cuda()) t.cpu();
}

// ---- bench update ------------------------------------------------------------------------
struct UpdateArgs {
  RunArgs run;
  std::string agent;
} g_update;

int run_update() {
  auto overrides = g_update.run.overrides;
  if (!g_update.agent.empty()) overrides.insert(overrides.begin(), "agent.name=" + g_update.agent);
  Bench<UpdateBenchConfig> bench(g_update.run, "bench-update", overrides);
  const auto& cfg = bench.cfg;
  const auto& dev = bench.device;
  auto& table = bench.report.table();
  table << "agent " << cfg.agent.name << ", batch " << cfg.batch << ", chunk " << cfg.horizon << "x" << cfg.act_dim
        << "\n threads  steps/s  ms/step  GFLOP/step  GFLOP/s  GEMM GFLOP/s  ratio   phases (ms/step, share)\n";
  double sps1 = 0;
  for (int64_t T : cfg.thread_counts) {
    configure_threads(int(T), int(cfg.runtime.blas_threads));
    torch::manual_seed(uint64_t(cfg.runtime.seed));
    auto agent = find_agent(cfg.agent.name).make(*cfg.agent.params, context(cfg.obs_dim, cfg.act_dim, cfg.horizon, dev));
    auto batch = synthetic_batch(cfg.batch, cfg.obs_dim, cfg.act_dim, cfg.horizon, dev);
    for (int64_t k = 0; k < cfg.warmup; ++k) agent->update(batch);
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
    row.set("gemm_shape", fmt::format("{}x{}x{}", n_samples, cfg.gemm_width, cfg.gemm_width));
    if (macs > 0) {
      row.set("gflop_per_step", gflop);
      row.set("gflops", gflop / step_s);
      row.set("fraction_of_gemm", gflop / step_s / gemm);
    }
    if (T == cfg.thread_counts.front()) sps1 = 1.0 / step_s;
    row.set("speedup_vs_first", (1.0 / step_s) / sps1);
    bench.report.add(row);
    table << fmt::format(" {:7d}  {:7.1f}  {:7.2f}  {:10.3f}  {:7.1f}  {:12.1f}  {:5.2f} ", T, 1.0 / step_s, 1e3 * step_s,
                         gflop, macs > 0 ? gflop / step_s : 0.0, gemm, macs > 0 ? gflop / step_s / gemm : 0.0)
          << ph.str() << "\n";
  }
  return bench.report.finish();
}

// ---- bench act ---------------------------------------------------------------------------
RunArgs g_act;

int run_act() {
  Bench<ActBenchConfig> bench(g_act, "bench-act", g_act.overrides);
  const auto& cfg = bench.cfg;
  const auto& dev = bench.device;
  auto& table = bench.report.table();
  table << "agent " << cfg.agent.name << " (best of N over Euler samples)\n  nfe    n  batch  median ms  p99 ms  chunks/s\n";
  for (int64_t nfe : cfg.nfes)
    for (int64_t n : cfg.samples) {
      // The agent's settings with this NFE and N (keys of its schema: flow.nfe, num_samples).
      auto overrides = g_act.overrides;
      overrides.push_back("agent.flow.nfe=" + std::to_string(nfe));
      overrides.push_back("agent.num_samples=" + std::to_string(n));
      const auto setting = load_config<ActBenchConfig>(g_act.config, overrides);
      torch::manual_seed(uint64_t(cfg.runtime.seed));
      auto agent = find_agent(cfg.agent.name).make(*setting.agent.params, context(cfg.obs_dim, cfg.act_dim, cfg.horizon, dev));
      for (int64_t batch : cfg.batches) {
        auto obs = torch::randn({batch, cfg.obs_dim}, dev);
        const auto ms = time_ms([&] { sync(dev, agent->act(obs)); }, 3, cfg.min_repeats, cfg.max_repeats,
                                cfg.seconds_per_setting);
        const double med = quantile(ms, 0.5), p99 = quantile(ms, 0.99);
        Json row = Json::object();
        row.set("nfe", nfe);
        row.set("n", n);
        row.set("batch", batch);
        row.set("latency_ms_median", med);
        row.set("latency_ms_p99", p99);
        row.set("chunks_per_s", double(batch) / (med / 1e3));
        row.set("repeats", int64_t(ms.size()));
        bench.report.add(row);
        table << fmt::format("  {:3d}  {:3d}  {:5d}  {:9.3f}  {:6.3f}  {:8.0f}\n", nfe, n, batch, med, p99,
                             double(batch) / (med / 1e3));
      }
    }
  return bench.report.finish();
}

// ---- bench env ---------------------------------------------------------------------------
struct EnvArgs {
  RunArgs run;
  std::string task;
} g_env;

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
    bench.report.add(row);
    table << fmt::format("  single env, random actions                 {:10.0f} steps/s\n", sps);
  }
  // E envs in lockstep: random actions, inference alone, and both.
  const int64_t E = cfg.num_envs, H = cfg.horizon;
  for (int64_t T : cfg.thread_counts) {
    configure_threads(int(T), int(cfg.runtime.blas_threads));
    VecEnv vec(cfg.task, E, int(T), cfg.observation.spec());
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
