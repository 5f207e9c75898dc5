#include "otql/runner/train.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "envs/registry.h"
#include "otql/dataset.h"
#include "otql/files.h"
#include "otql/machine.h"
#include "otql/run_dir.h"

namespace fs = std::filesystem;

namespace otql {

EvalResult evaluate(Agent& agent, const std::string& task, int64_t episodes, int64_t horizon, uint64_t seed,
                    const torch::Device& device) {
  std::vector<std::unique_ptr<Env>> envs;
  for (int64_t e = 0; e < episodes; ++e) envs.push_back(make_task(task));
  const int64_t do_ = envs[0]->observation_space().dim, da = envs[0]->action_space().dim;
  std::vector<float> obs(size_t(episodes * do_));
  std::vector<char> active(size_t(episodes), 1);
  std::vector<double> ret(size_t(episodes), 0), len(size_t(episodes), 0);
  std::vector<char> success(size_t(episodes), 0);
  EvalResult r;
  for (int64_t e = 0; e < episodes; ++e) envs[size_t(e)]->reset(seed * 100003 + uint64_t(e), obs.data() + e * do_);
  double act_ms = 0;
  int64_t chunks = 0;
  for (;;) {
    std::vector<int64_t> idx;
    for (int64_t e = 0; e < episodes; ++e)
      if (active[size_t(e)]) idx.push_back(e);
    if (idx.empty()) break;
    auto batch = torch::empty({int64_t(idx.size()), do_});
    for (size_t k = 0; k < idx.size(); ++k)
      std::copy(obs.begin() + idx[k] * do_, obs.begin() + (idx[k] + 1) * do_, batch.data_ptr<float>() + k * do_);
    const auto t0 = std::chrono::steady_clock::now();
    auto chunk = agent.act(batch.to(device)).to(torch::kCPU).contiguous();
    act_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ++chunks;
    for (size_t k = 0; k < idx.size(); ++k) {
      const int64_t e = idx[k];
      const auto cr = run_chunk(*envs[size_t(e)], chunk.data_ptr<float>() + int64_t(k) * horizon * da, int(horizon),
                                1.0, obs.data() + e * do_);
      ret[size_t(e)] += cr.discounted_reward;
      len[size_t(e)] += cr.steps;
      success[size_t(e)] |= cr.success;
      r.unstable += cr.unstable;
      if (cr.terminated || cr.truncated) active[size_t(e)] = 0;
    }
  }
  for (int64_t e = 0; e < episodes; ++e) {
    r.success_rate += success[size_t(e)] / double(episodes);
    r.mean_return += ret[size_t(e)] / double(episodes);
    r.mean_length += len[size_t(e)] / double(episodes);
  }
  r.nfe_per_action = double(agent.nfe_per_chunk()) / double(horizon);
  r.ms_per_chunk = act_ms / double(std::max<int64_t>(chunks, 1));
  return r;
}

void add_eval_fields(Json& j, const EvalResult& r) {
  j.set("success_rate", r.success_rate);
  j.set("mean_return", r.mean_return);
  j.set("mean_length", r.mean_length);
  j.set("nfe_per_action", r.nfe_per_action);
  j.set("ms_per_chunk", r.ms_per_chunk);
  j.set("unstable_episodes", r.unstable);
}

void save_checkpoint(Agent& agent, const std::string& path) {
  torch::serialize::OutputArchive out;
  agent.model().save(out);
  int k = 0;
  for (auto* opt : agent.optimizers()) {
    torch::serialize::OutputArchive o;
    opt->save(o);
    out.write("optimizer" + std::to_string(k++), o);
  }
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  out.save_to(tmp);
  fs::rename(tmp, path);
}

void load_checkpoint(Agent& agent, const std::string& path) {
  if (!fs::exists(path)) throw std::invalid_argument(path + ": checkpoint not found");
  try {
    torch::serialize::InputArchive in;
    in.load_from(path);
    agent.model().load(in);
    int k = 0;
    for (auto* opt : agent.optimizers()) {
      torch::serialize::InputArchive o;
      if (in.try_read("optimizer" + std::to_string(k++), o)) opt->load(o);
    }
  } catch (const c10::Error& e) {
    throw std::invalid_argument(path + ": cannot load checkpoint into this agent: " + e.what_without_backtrace());
  }
}

std::unique_ptr<Agent> load_run_agent(const std::string& run_dir, const std::string& checkpoint, TrainConfig& cfg,
                                      const torch::Device& device) {
  cfg = load_config<TrainConfig>(run_dir + "/config.yaml", {});
  auto env = make_task(cfg.task);
  AgentContext ctx;
  ctx.obs_dim = env->observation_space().dim, ctx.act_dim = env->action_space().dim;
  ctx.horizon = cfg.runner.horizon, ctx.gamma = cfg.runner.gamma, ctx.device = device;
  auto agent = find_agent(cfg.agent.name).make(*cfg.agent.params, ctx);  // statistics come from the checkpoint
  std::string ckpt = checkpoint;
  if (ckpt.empty()) {
    std::ifstream last(run_dir + "/checkpoints/last");
    if (!last) throw std::invalid_argument(run_dir + ": no checkpoints/last (was the run started?)");
    std::getline(last, ckpt);
    ckpt = run_dir + "/checkpoints/" + ckpt;
  }
  load_checkpoint(*agent, ckpt);
  return agent;
}

void run_training(const TrainConfig& cfg, const torch::Device& device, RunDir& run_dir) {
  auto env = make_task(cfg.task);
  const int64_t do_ = env->observation_space().dim, da = env->action_space().dim;
  if (cfg.dataset.path.empty()) throw ConfigError("dataset.path: a dataset file is needed for mode=offline");
  auto data = read_dataset(cfg.dataset.path, do_, da);
  relabel_single_task(data, [&](const float* o) { return env->success_from_obs(o); });
  int64_t successes = 0;
  for (auto t : data.terminals) successes += t;
  spdlog::info("dataset {}: {} transitions, {} success states for {}", cfg.dataset.path, data.n, successes, cfg.task);

  ReplayBufferOptions bo;
  bo.horizon = cfg.runner.horizon;
  bo.gamma = cfg.runner.gamma;
  bo.online_capacity = 0;
  bo.offline_ratio = cfg.runner.offline_ratio;
  ReplayBuffer buffer(do_, da, bo);
  buffer.add_offline(data);
  data = TransitionData{};  // the buffer holds the only copy

  AgentContext ctx;
  ctx.obs_dim = do_, ctx.act_dim = da, ctx.horizon = cfg.runner.horizon, ctx.gamma = cfg.runner.gamma;
  ctx.device = device;
  std::vector<float> am, as;
  buffer.offline_stats(ctx.obs_mean, ctx.obs_std, am, as);
  auto agent = find_agent(cfg.agent.name).make(*cfg.agent.params, ctx);

  fs::create_directories(run_dir.file("checkpoints"));
  std::ofstream eval_csv(run_dir.file("eval.csv"));
  eval_csv << "step,wall_time_s,success_rate,mean_return,mean_length,nfe_per_action,ms_per_chunk,unstable\n";
  Json best = Json::object(), last = Json::object();
  double best_success = -1;
  Progress progress("train " + cfg.agent.name, cfg.runner.steps, 10.0);
  Metrics acc;
  int64_t acc_n = 0;
  const auto t_start = std::chrono::steady_clock::now();
  for (int64_t step = 1; step <= cfg.runner.steps; ++step) {
    const auto m = agent->update(buffer.sample(cfg.runner.batch, device));
    if (acc.empty()) acc = m, std::for_each(acc.begin(), acc.end(), [](auto& kv) { kv.second = 0; });
    for (size_t k = 0; k < m.size(); ++k) acc[k].second += m[k].second;
    ++acc_n;
    if (step % cfg.runner.log_every == 0 || step == cfg.runner.steps) {
      for (auto& kv : acc) kv.second /= double(acc_n);
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      auto row = acc;
      row.push_back({"steps_per_s", double(step) / el});
      run_dir.log_metrics(step, row);
      progress.update(step, fmt::format("{} {:.4f}", acc[0].first, acc[0].second));
      for (auto& kv : acc) kv.second = 0;
      acc_n = 0;
    }
    if (step % cfg.runner.eval_every == 0 || step == cfg.runner.steps) {
      const auto r = evaluate(*agent, cfg.task, cfg.runner.eval_episodes, cfg.runner.horizon,
                              uint64_t(cfg.runtime.seed) + 1, device);
      eval_csv << step << "," << run_dir.elapsed_s() << "," << r.success_rate << "," << r.mean_return << ","
               << r.mean_length << "," << r.nfe_per_action << "," << r.ms_per_chunk << "," << r.unstable << "\n";
      eval_csv.flush();
      spdlog::info("eval step {}: success {:.2f}, return {:.1f}, length {:.0f}, {:.2f} ms/chunk", step, r.success_rate,
                   r.mean_return, r.mean_length, r.ms_per_chunk);
      Json j = Json::object();
      j.set("step", step);
      add_eval_fields(j, r);
      last = j;
      if (r.success_rate > best_success) best_success = r.success_rate, best = j;
    }
    if (step % cfg.runner.checkpoint_every == 0 || step == cfg.runner.steps) {
      const std::string name = "step_" + std::to_string(step) + ".pt";
      save_checkpoint(*agent, run_dir.file("checkpoints/" + name));
      write_file_atomic(run_dir.file("checkpoints/last"), name + "\n");
    }
  }
  Json summary = Json::object();
  summary.set("task", cfg.task);
  summary.set("agent", cfg.agent.name);
  summary.set("seed", cfg.runtime.seed);
  summary.set("final", last);
  summary.set("best", best);
  summary.set("wall_time_s", run_dir.elapsed_s());
  summary.set("gradient_steps_per_s",
              double(cfg.runner.steps) /
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count());
  summary.set("machine", machine_info());
  run_dir.write_summary(summary);
}

}  // namespace otql
