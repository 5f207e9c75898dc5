// `otql serve`: a run's policy behind gRPC (otql/serve/server.h, proto/otql_policy.proto).
// `otql sim-client`: a robot stand-in that drives a simulated task through such a server.
// `otql bench serve`: concurrent clients on loopback: latency, throughput, batch sizes, errors.
#include <signal.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <filesystem>
#include <iostream>
#include <random>
#include <thread>

#include "envs/registry.h"
#include "otql/cli/common.h"
#include "otql/core/errors.h"
#include "otql/core/files.h"
#include "otql/core/machine.h"
#include "otql/data/dataset.h"
#include "otql/serve/client.h"
#include "otql/serve/server.h"

namespace fs = std::filesystem;

namespace otql::cli {

namespace {

namespace v1 = ::otql::serve::v1;

struct ServeArgs {
  RunArgs run_args;  // --config, overrides (no --out: the run directory is --run)
  std::string run, checkpoint, policy, listen, token, token_file, tls_cert, tls_key, episodes, port_file;
  bool insecure = false, watch = false;
} g_serve;

// SIGTERM / SIGINT / SIGHUP are blocked in every thread (the server's included) and taken by
// sigtimedwait in run_serve.
sigset_t blocked_signals() {
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGTERM);
  sigaddset(&s, SIGINT);
  sigaddset(&s, SIGHUP);
  return s;
}

// What --watch compares: the run's checkpoints/last (its text) or the policy file (size and
// modification time). A change means a new policy to load.
std::string watched_state() {
  std::error_code ec;
  if (!g_serve.run.empty()) {
    if (!g_serve.checkpoint.empty()) {
      const std::string p = g_serve.checkpoint.find('/') == std::string::npos ? g_serve.run + "/checkpoints/" + g_serve.checkpoint
                                                                              : g_serve.checkpoint;
      const auto t = fs::last_write_time(p, ec);
      return ec ? "" : std::to_string(fs::file_size(p, ec)) + "@" + std::to_string(t.time_since_epoch().count());
    }
    try {
      return read_file(g_serve.run + "/checkpoints/last");
    } catch (const std::exception&) {
      return "";
    }
  }
  const auto t = fs::last_write_time(g_serve.policy, ec);
  return ec ? "" : std::to_string(fs::file_size(g_serve.policy, ec)) + "@" + std::to_string(t.time_since_epoch().count());
}

int run_serve() {
  auto cfg = load_config<ServeCommandConfig>(g_serve.run_args.config, g_serve.run_args.overrides);
  const std::string file = g_serve.run_args.config.empty() ? "<defaults>" : g_serve.run_args.config;
  auto& sc = cfg.serve;
  if (!g_serve.listen.empty()) sc.listen = g_serve.listen;
  if (!g_serve.tls_cert.empty()) sc.tls_cert = g_serve.tls_cert;
  if (!g_serve.tls_key.empty()) sc.tls_key = g_serve.tls_key;
  if (!g_serve.token_file.empty()) sc.token_file = g_serve.token_file;
  if (!g_serve.episodes.empty()) sc.episodes = g_serve.episodes;
  if (g_serve.insecure) sc.insecure = true;
  // Bad input stops here, before anything is loaded or bound.
  if (g_serve.run.empty() == g_serve.policy.empty())
    throw std::invalid_argument("give --run DIR (a run of otql train) or --policy FILE (written by otql export)");
  if (!g_serve.checkpoint.empty() && g_serve.run.empty()) throw std::invalid_argument("--checkpoint: needs --run DIR");
  if (!g_serve.policy.empty() && sc.backend == "agent")
    throw std::invalid_argument("serve.backend: agent needs --run DIR (a --policy file is TorchScript)");
  if (sc.tls_cert.empty() != sc.tls_key.empty())
    throw std::invalid_argument("--tls-cert / --tls-key (serve.tls_cert / serve.tls_key): give both or neither");
  for (const auto& [what, path] : {std::pair{"serve.tls_cert", sc.tls_cert}, std::pair{"serve.tls_key", sc.tls_key}})
    if (!path.empty()) require_regular_file(path, what);
  if (!g_serve.token.empty() && !sc.token_file.empty())
    throw std::invalid_argument("--token and --token-file (serve.token_file): give one");
  const std::string token = !g_serve.token.empty() ? g_serve.token : serve::read_token_file(sc.token_file);
  std::string episodes = sc.episodes;
  if (episodes.empty() && !g_serve.run.empty()) episodes = g_serve.run + "/episodes";
  const torch::Device device(apply_runtime(cfg.runtime, file));
  if (!device.is_cpu()) spdlog::warn("serve: the policy runs on the CPU (device {} ignored)", device.str());

  const auto load = [&](uint64_t version) {
    return g_serve.run.empty() ? serve::ServedPolicy::from_file(g_serve.policy, version)
                               : serve::ServedPolicy::from_run(g_serve.run, g_serve.checkpoint, version, sc.backend);
  };
  std::string seen = watched_state();
  auto policy = load(0);
  const sigset_t sigs = blocked_signals();
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);  // before any server thread exists
  serve::ServerOptions opt;
  opt.cfg = sc, opt.token = token, opt.episodes_dir = episodes, opt.seed = uint64_t(cfg.runtime.seed);
  serve::PolicyServer server(opt, policy);
  const auto& sp = policy->spec();
  std::string cams;
  for (const auto& c : sp.cameras) cams += fmt::format(" + {} {}x{}", c.name, c.height, c.width);
  spdlog::info("serve: {} on {}: state {}{}{} -> chunk {} x {} ({} backend, {:.0f} Hz), source {}; episodes -> {}", sp.agent,
               sp.task, sp.state_dim, cams, sp.instruction ? " + instruction" : "", sp.horizon, sp.action_dim,
               policy->backend(), sp.control_hz, sp.source, episodes.empty() ? "(none)" : episodes);
  if (!g_serve.port_file.empty()) write_file_atomic(g_serve.port_file, std::to_string(server.port()) + "\n");
  // Hot swap: SIGHUP, or (--watch) a new checkpoint in the run / a rewritten policy file. The
  // new policy is loaded and probed beside the served one and swapped in between batches, one
  // version up; a policy that fails to load is logged and the old one stays.
  uint64_t version = 0;
  int sig = 0;
  for (;;) {
    const timespec second{1, 0};
    sig = sigtimedwait(&sigs, nullptr, &second);
    if (sig == SIGTERM || sig == SIGINT) break;
    const bool hup = sig == SIGHUP;
    if (!hup && !g_serve.watch) continue;
    const std::string now = watched_state();
    if (!hup && (now == seen || now.empty())) continue;
    try {
      auto next = load(version + 1);
      server.swap(next);
      ++version, seen = now;
      spdlog::info("serve: {}: policy version {} from {}", hup ? "SIGHUP" : "--watch", version, next->spec().source);
    } catch (const std::exception& e) {
      seen = now;  // not retried until it changes again (or SIGHUP)
      spdlog::error("serve: {}: the new policy was not loaded, version {} stays: {}", hup ? "SIGHUP" : "--watch", version,
                    e.what());
    }
  }
  spdlog::info("serve: {} received, shutting down", sig == SIGTERM ? "SIGTERM" : "SIGINT");
  server.shutdown(5);
  return 0;
}

// ---- sim-client ------------------------------------------------------------------------------

struct SimArgs {
  std::string server = "127.0.0.1:50051", token, token_file, demos, json, tls_ca, client = "otql sim-client", instruction;
  int64_t rounds = 1, round_episodes = 10, demo_episodes = 10, seed = 0, retry_s = 600;
} g_sim;
const CLI::App* g_sim_app = nullptr;

std::string status_text(const grpc::Status& s) {
  return "gRPC " + std::to_string(int(s.error_code())) + ": " + s.error_message();
}

// Only a transient failure is tried again: UNAVAILABLE (no policy yet, the server restarting,
// a trainer resumed mid-round) and RESOURCE_EXHAUSTED (a full episode store, too many streams),
// with exponential backoff from 0.2 s, capped at 10 s, until --retry-s has passed in all. A bad
// request, a broken policy or a refused token fail at once. An episode whose acknowledgement was
// lost may be stored twice (at least once, never lost).
template <class F>
grpc::Status with_retry(const char* what, F call) {
  const auto t0 = std::chrono::steady_clock::now();
  double wait_s = 0.2;
  for (;;) {
    const auto st = call();
    const auto c = st.error_code();
    const bool transient = c == grpc::StatusCode::UNAVAILABLE || c == grpc::StatusCode::RESOURCE_EXHAUSTED;
    const double spent = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!transient || spent + wait_s > double(g_sim.retry_s)) return st;
    spdlog::warn("sim-client: {}: {}; trying again in {:.1f} s", what, st.error_message(), wait_s);
    std::this_thread::sleep_for(std::chrono::milliseconds(int64_t(wait_s * 1000)));
    wait_s = std::min(10.0, wait_s * 2);
  }
}

// The frames of one observation (cameras one after the other, S×S×3 each) as Image messages.
void add_images(google::protobuf::RepeatedPtrField<v1::Image>* out, const v1::Spec& spec, const uint8_t* frames) {
  for (const auto& c : spec.cameras()) {
    auto* im = out->Add();
    const size_t n = size_t(c.height()) * c.width() * c.channels();
    im->set_camera(c.name()), im->set_height(c.height()), im->set_width(c.width()), im->set_channels(c.channels());
    im->set_dtype("uint8");
    im->set_data(reinterpret_cast<const char*>(frames), n);
    frames += n;
  }
}

void send_or_throw(serve::Client& c, const v1::Episode& ep, v1::EpisodeAck& ack) {
  const auto st = with_retry("SendEpisode", [&] { return c.send_episode(ep, ack); });
  if (!st.ok()) throw std::runtime_error("SendEpisode: " + status_text(st));
}

int run_sim_client() {
  const std::string token = !g_sim.token.empty() ? g_sim.token : serve::read_token_file(g_sim.token_file);
  TransitionData demos;
  serve::Client client(g_sim.server, token, false, g_sim.tls_ca, 600);
  // No silent wait: a server that is not there, or speaks TLS to a plaintext client (or the
  // reverse), is named within seconds.
  if (auto st = client.connect(10); !st.ok()) throw std::invalid_argument("--server " + g_sim.server + ": " + st.error_message());
  v1::Spec spec;
  // UNAVAILABLE is waited out: a trainer serves its first policy a moment after it listens.
  if (auto st = with_retry("GetSpec", [&] { return client.spec(spec); }); !st.ok())
    throw std::runtime_error("GetSpec at " + g_sim.server + ": " + status_text(st));
  // What the server offers decides what can be asked of it.
  if (g_sim.rounds > 1 && !spec.rounds())
    throw std::invalid_argument("--rounds " + std::to_string(g_sim.rounds) + ": the server at " + g_sim.server +
                                " serves a fixed policy (GetSpec.rounds is false: no trainer behind it), so policy version 1 "
                                "would never come; use --rounds 1, or run `otql train` with runner.rounds.source: external");
  if (!spec.stores_episodes())
    throw std::invalid_argument("the server at " + g_sim.server + " stores no episodes (GetSpec.stores_episodes is false); "
                                "start `otql serve` with --run DIR or --episodes DIR");
  auto env = make_task(spec.task());
  const int64_t od = env->observation_space().dim, ad = env->action_space().dim, H = spec.horizon();
  if (od != int64_t(spec.state_dim()) || ad != int64_t(spec.action_dim()))
    throw std::invalid_argument("the server's policy (" + spec.task() + ") does not fit the task's widths here");
  // A policy with cameras: the task renders them, and every request and step carries the frames.
  std::vector<std::string> cams;
  for (const auto& c : spec.cameras()) {
    if (c.height() != c.width() || c.height() != spec.cameras(0).height() || c.channels() != 3)
      throw std::invalid_argument("the server's camera '" + c.name() + "' is not S x S x 3 like the others");
    cams.push_back(c.name());
  }
  if (!cams.empty()) env->enable_pixels(int(spec.cameras(0).height()), cams);
  if (!g_sim.instruction.empty() && !spec.takes_instruction())
    throw std::invalid_argument("--instruction: the server's policy takes no instruction");
  const size_t frame_bytes = size_t(env->image_bytes());
  std::vector<uint8_t> frames(frame_bytes), demo_frames(frame_bytes);
  if (!g_sim.demos.empty()) {
    demos = read_dataset(g_sim.demos, od, ad, !cams.empty());
    if (!cams.empty() && (demos.cameras != cams || demos.image_size != int64_t(spec.cameras(0).height())))
      throw std::invalid_argument("--demos: " + g_sim.demos + ": its frames are not those of the server's cameras");
  }
  // The frames of row t of the demos (next: of its successor), camera after camera.
  const auto demo_images = [&](int64_t t, bool next) {
    const size_t f = frame_bytes / std::max<size_t>(cams.size(), 1);
    for (size_t k = 0; k < cams.size(); ++k) {
      const auto& src = next ? demos.next_images[k] : demos.images[k];
      std::copy_n(src.begin() + long(size_t(t) * f), f, demo_frames.begin() + long(k * f));
    }
    return demo_frames.data();
  };
  spdlog::info("sim-client: {} on {} (H = {}), policy version {}", spec.agent(), spec.task(), H, spec.policy_version());
  Json rows = Json::array();
  int64_t demo_cursor = 0, sent = 0;
  for (int64_t round = 0; round < g_sim.rounds; ++round) {
    const bool demo_round = round == 0 && !g_sim.demos.empty();
    // Each round after the first waits for the policy trained on the rounds before it.
    for (auto t0 = std::chrono::steady_clock::now(), said = t0;;) {
      if (auto st = with_retry("GetSpec", [&] { return client.spec(spec); }); !st.ok())
        throw std::runtime_error("GetSpec: " + status_text(st));
      if (int64_t(spec.policy_version()) >= round || demo_round || g_sim.rounds == 1) break;
      const auto now = std::chrono::steady_clock::now();
      if (now - t0 > std::chrono::hours(6))
        throw std::runtime_error("waited 6 h for policy version " + std::to_string(round));
      if (now - said > std::chrono::seconds(30) || said == t0) {
        spdlog::info("sim-client: round {} waits for policy version {} (the trainer is training on the last round's "
                     "episodes; now serving version {}, {} episodes stored)", round + 1, round, spec.policy_version(),
                     spec.stored_episodes());
        said = now + std::chrono::milliseconds(1);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    int64_t successes = 0;
    const int64_t n = demo_round ? g_sim.demo_episodes : g_sim.round_episodes;
    for (int64_t e = 0; e < n; ++e) {
      v1::Episode ep;
      ep.set_client(g_sim.client);
      bool success = false;
      if (demo_round) {  // the next episode of the dataset, as a teleoperated demo
        if (demo_cursor >= demos.n) throw std::invalid_argument("--demos: " + g_sim.demos + " has fewer than " + std::to_string(n) + " episodes");
        int64_t t = demo_cursor;
        for (; t < demos.n; ++t) {
          auto* s = ep.add_steps();
          s->mutable_state()->Add(demos.observations.begin() + t * od, demos.observations.begin() + (t + 1) * od);
          s->mutable_action()->Add(demos.actions.begin() + t * ad, demos.actions.begin() + (t + 1) * ad);
          if (!cams.empty()) add_images(s->mutable_images(), spec, demo_images(t, false));
          s->set_success(env->success_from_obs(demos.next_observations.data() + t * od));
          success = success || s->success();
          if (demos.episode_ends[size_t(t)]) break;
        }
        t = std::min(t, demos.n - 1);
        ep.mutable_final_state()->Add(demos.next_observations.begin() + t * od, demos.next_observations.begin() + (t + 1) * od);
        if (!cams.empty()) add_images(ep.mutable_final_images(), spec, demo_images(t, true));
        ep.set_timeout(demos.timeouts[size_t(t)] != 0);
        ep.set_demo(true);
        demo_cursor = t + 1;
      } else {
        std::vector<float> obs(static_cast<size_t>(od)), next(static_cast<size_t>(od));
        env->reset(uint64_t(g_sim.seed) * 100003 + uint64_t(sent), obs.data());
        if (!cams.empty()) env->write_image(frames.data());
        uint64_t version = 0;
        bool versioned = false;
        for (int64_t t = 0; t < env->max_episode_steps();) {
          v1::ActResponse r;
          // The chunk's noise from a seed of its own: the episode can be replayed exactly.
          const uint64_t seed = uint64_t(g_sim.seed) * 1000003 + uint64_t(sent) * 1009 + uint64_t(t);
          v1::ActRequest req;
          req.mutable_state()->Add(obs.begin(), obs.end());
          req.set_seed(seed);
          if (!cams.empty()) add_images(req.mutable_images(), spec, frames.data());
          if (!g_sim.instruction.empty()) req.set_instruction(g_sim.instruction);
          const auto st = with_retry("Act", [&] { return client.act(req, r); });
          if (!st.ok()) throw std::runtime_error("Act: " + status_text(st));
          if (versioned && r.policy_version() != version)
            spdlog::warn("sim-client: policy version changed within an episode ({} -> {})", version, r.policy_version());
          version = r.policy_version(), versioned = true;
          StepResult res;
          for (int64_t i = 0; i < H && t < env->max_episode_steps(); ++i, ++t) {
            const float* a = r.actions().data() + i * ad;
            res = env->step(a, next.data());
            auto* s = ep.add_steps();
            s->mutable_state()->Add(obs.begin(), obs.end());
            if (!cams.empty()) {
              add_images(s->mutable_images(), spec, frames.data());
              env->write_image(frames.data());  // the frames of `next`
            }
            s->mutable_action()->Add(a, a + ad);
            s->set_reward(float(res.reward));
            s->set_success(res.success);
            success = success || res.success;
            obs = next;
            if (res.terminated || res.truncated) break;
          }
          if (res.terminated || res.truncated) {
            ep.set_timeout(res.truncated && !res.terminated);
            break;
          }
          if (t >= env->max_episode_steps()) ep.set_timeout(true);
        }
        ep.mutable_final_state()->Add(obs.begin(), obs.end());
        if (!cams.empty()) add_images(ep.mutable_final_images(), spec, frames.data());
        if (!g_sim.instruction.empty()) ep.set_instruction(g_sim.instruction);
        ep.set_has_rewards(true);
        ep.set_policy_version(version);
      }
      v1::EpisodeAck ack;
      send_or_throw(client, ep, ack);
      successes += success;
      ++sent;
      Json row = Json::object();
      row.set("round", round + 1);
      row.set("episode_id", int64_t(ack.episode_id()));
      row.set("demo", ep.demo());
      row.set("steps", int64_t(ep.steps_size()));
      row.set("success", success);
      row.set("policy_version", int64_t(ep.policy_version()));
      rows.push(row);
    }
    std::cout << fmt::format("round {}: {} {}episodes, success {:.2f}\n", round + 1, n, demo_round ? "demo " : "",
                             double(successes) / double(std::max<int64_t>(n, 1)))
              << std::flush;
  }
  write_report_json(g_sim.json, rows, option_settings(*g_sim_app));
  return 0;
}

// ---- bench serve ------------------------------------------------------------------------------

struct BenchServeArgs {
  std::string server = "127.0.0.1:50051", token, json;
  std::vector<int64_t> clients{1, 4, 16};
  int64_t requests = 1000;
} g_bench;
const CLI::App* g_bench_app = nullptr;

double pct(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[size_t(std::min<double>(double(v.size() - 1), std::floor(q * double(v.size() - 1) + 0.5)))];
}

int run_bench_serve() {
  serve::Client probe(g_bench.server, g_bench.token);
  v1::Spec spec;
  if (auto st = probe.spec(spec); !st.ok()) throw std::runtime_error("GetSpec at " + g_bench.server + ": " + status_text(st));
  Json rows = Json::array();
  for (const int64_t C : g_bench.clients) {
    if (C < 1) throw std::invalid_argument("--clients: at least 1");
    std::vector<std::vector<double>> lat(static_cast<size_t>(C)), batch(static_cast<size_t>(C)), server_ms(static_cast<size_t>(C));
    std::atomic<int64_t> errors{0};
    std::string first_error;
    std::mutex err_mu;
    std::vector<std::unique_ptr<serve::Client>> clients;
    for (int64_t c = 0; c < C; ++c) clients.push_back(std::make_unique<serve::Client>(g_bench.server, g_bench.token, true));
    for (auto& c : clients) {  // connect before the clock starts
      v1::Spec s;
      c->spec(s);
    }
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> threads;
    for (int64_t c = 0; c < C; ++c)
      threads.emplace_back([&, c] {
        std::mt19937 rng(uint32_t(c + 1));
        std::normal_distribution<float> nd;
        std::vector<float> state(spec.state_dim());
        for (int64_t i = 0; i < g_bench.requests; ++i) {
          for (auto& x : state) x = nd(rng);
          v1::ActResponse r;
          const auto a = std::chrono::steady_clock::now();
          const auto st = clients[size_t(c)]->act(state, std::nullopt, r);
          const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count();
          if (!st.ok() || r.actions_size() != int(spec.horizon() * spec.action_dim())) {
            if (errors++ == 0) {
              std::lock_guard<std::mutex> lock(err_mu);
              first_error = st.ok() ? "wrong chunk size" : status_text(st);
            }
            continue;
          }
          lat[size_t(c)].push_back(ms);
          batch[size_t(c)].push_back(r.batch_size());
          server_ms[size_t(c)].push_back(r.queue_ms() + r.inference_ms());
        }
      });
    for (auto& t : threads) t.join();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<double> all, b, srv;
    for (int64_t c = 0; c < C; ++c) {
      all.insert(all.end(), lat[size_t(c)].begin(), lat[size_t(c)].end());
      b.insert(b.end(), batch[size_t(c)].begin(), batch[size_t(c)].end());
      srv.insert(srv.end(), server_ms[size_t(c)].begin(), server_ms[size_t(c)].end());
    }
    double mean_b = 0;
    for (double x : b) mean_b += x / double(std::max<size_t>(b.size(), 1));
    const double max_b = b.empty() ? 0 : *std::max_element(b.begin(), b.end());
    std::cout << fmt::format("{:>2} clients x {}: p50 {:.2f} ms, p99 {:.2f} ms (server side p50 {:.2f} ms), {:.0f} req/s, "
                             "batch size mean {:.2f} max {:.0f}, errors {}{}\n",
                             C, g_bench.requests, pct(all, 0.5), pct(all, 0.99), pct(srv, 0.5), double(all.size()) / wall,
                             mean_b, max_b, errors.load(), first_error.empty() ? "" : " (first: " + first_error + ")");
    Json row = Json::object();
    row.set("bench", std::string("serve"));
    row.set("task", spec.task());
    row.set("agent", spec.agent());
    row.set("clients", C);
    row.set("requests_per_client", g_bench.requests);
    row.set("ok", int64_t(all.size()));
    row.set("errors", errors.load());
    row.set("p50_ms", pct(all, 0.5));
    row.set("p99_ms", pct(all, 0.99));
    row.set("server_p50_ms", pct(srv, 0.5));
    row.set("requests_per_s", double(all.size()) / wall);
    row.set("batch_size_mean", mean_b);
    row.set("batch_size_max", max_b);
    row.set("batch_window_ms", spec.batch_window_ms());
    rows.push(row);
  }
  write_report_json(g_bench.json, rows, option_settings(*g_bench_app));
  return 0;
}

}  // namespace

void register_serve(CLI::App& app, std::function<int()>& action) {
  auto* s = app.add_subcommand("serve", "serve a policy over gRPC (proto/otql_policy.proto): Act, StreamAct, SendEpisode");
  s->add_option("--run", g_serve.run, "run directory of `otql train` (its agent answers; serve.backend=torchscript: exported in memory)");
  s->add_option("--checkpoint", g_serve.checkpoint, "with --run: a checkpoint name in DIR/checkpoints/ or a path (default: last)");
  s->add_option("--policy", g_serve.policy, "a policy file written by `otql export` (instead of --run)");
  s->add_option("--listen", g_serve.listen, "host:port (serve.listen; default 127.0.0.1:50051; port 0: any free port)");
  s->add_option("--token", g_serve.token, "shared token every call must send (metadata authorization: Bearer <token>)");
  s->add_option("--token-file", g_serve.token_file, "a file holding the token (serve.token_file)");
  s->add_option("--tls-cert", g_serve.tls_cert, "PEM certificate chain (serve.tls_cert; with --tls-key)");
  s->add_option("--tls-key", g_serve.tls_key, "PEM private key (serve.tls_key)");
  s->add_option("--episodes", g_serve.episodes, "episode store folder (serve.episodes; default: DIR/episodes with --run)");
  s->add_option("--port-file", g_serve.port_file, "write the bound port to this file once listening");
  s->add_flag("--watch", g_serve.watch, "hot-swap to a new checkpoint of the run (or a rewritten --policy file) as it appears; SIGHUP reloads at any time");
  s->add_flag("--insecure", g_serve.insecure, "allow an address beyond loopback with neither token nor TLS (serve.insecure)");
  s->add_option("--config", g_serve.run_args.config, "YAML config (runtime keys, serve section)")->check(CLI::ExistingFile);
  s->add_option("overrides", g_serve.run_args.overrides, "config overrides section.key=value");
  s->footer("all config keys: otql config show --for serve");
  s->callback([&action] { action = run_serve; });

  auto* c = app.add_subcommand("sim-client", "a robot stand-in: drive the served policy's simulated task through `otql serve`");
  g_sim_app = c;
  c->add_option("--server", g_sim.server, "host:port of the server");
  c->add_option("--token", g_sim.token, "the server's token");
  c->add_option("--token-file", g_sim.token_file, "a file holding the token");
  c->add_option("--tls-ca", g_sim.tls_ca, "PEM file to verify a TLS server with");
  c->add_option("--rounds", g_sim.rounds, "rounds; round r > 1 waits for policy version r - 1 (default 1)");
  c->add_option("--round-episodes", g_sim.round_episodes, "episodes per round (default 10)");
  c->add_option("--demos", g_sim.demos, "HDF5 dataset: round 1 sends its first --demo-episodes episodes as demos");
  c->add_option("--demo-episodes", g_sim.demo_episodes, "demos in round 1 (default 10)");
  c->add_option("--seed", g_sim.seed, "episode start states and chunk noise seeds");
  c->add_option("--client", g_sim.client, "client name stored with each episode");
  c->add_option("--instruction", g_sim.instruction, "language instruction sent with every request (policies that take one)");
  c->add_option("--json", g_sim.json, "write one row per episode as JSON");
  c->add_option("--retry-s", g_sim.retry_s, "give up retrying UNAVAILABLE / RESOURCE_EXHAUSTED after this many seconds (default 600)")
      ->check(CLI::Range(int64_t(0), int64_t(86400)));
  c->callback([&action] { action = run_sim_client; });
}

void register_bench_serve(CLI::App* bench, std::function<int()>& action) {
  auto* b = bench->add_subcommand("serve", "load on a running `otql serve`: concurrent clients, p50/p99, req/s, batch sizes");
  g_bench_app = b;
  b->add_option("--server", g_bench.server, "host:port");
  b->add_option("--token", g_bench.token, "the server's token");
  b->add_option("--clients", g_bench.clients, "concurrent clients, one connection each (default 1 4 16)");
  b->add_option("--requests", g_bench.requests, "requests per client (default 1000)");
  b->add_option("--json", g_bench.json, "write the figures as JSON");
  b->callback([&action] { action = run_bench_serve; });
}

}  // namespace otql::cli
