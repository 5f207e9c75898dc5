// otql serve (otql/serve/): the gRPC server in process against the in-process agent: served
// chunks equal agent->act() for the same observation and seed, batching, auth, bad requests
// named by field, StreamAct (order, errors, a client that hangs up), hot swaps that never mix
// two policies, and the episode store (durable, nothing half-written when writes fail).
#include <ATen/CPUGeneratorImpl.h>
#include <catch2/catch.hpp>
#include <signal.h>
#include <sys/resource.h>

#include <atomic>
#include <fstream>
#include <random>
#include <filesystem>
#include <thread>

#include "agents/vla.h"
#include "envs/manip/manip_env.h"
#include "otql/nn/vla_backbone.h"
#include "otql/runner/export_policy.h"
#include "otql/runner/train.h"
#include "otql/serve/client.h"
#include "otql/serve/decode.h"
#include "otql/serve/server.h"

namespace fs = std::filesystem;
using namespace otql;
using namespace otql::serve;

namespace {

struct TestPolicy {
  TrainConfig cfg;
  std::unique_ptr<Agent> agent;
  std::string bytes;
};

TestPolicy make_policy(const std::vector<std::string>& overrides, uint64_t init_seed) {
  TestPolicy p;
  std::vector<std::string> o{"task=pointmaze-medium-task1", "runner.horizon=4", "agent.flow.hidden=[32,32]"};
  o.insert(o.end(), overrides.begin(), overrides.end());
  p.cfg = load_config<TrainConfig>("", o);
  auto env = make_task(p.cfg.task);
  AgentContext ctx;
  ctx.obs_dim = env->observation_space().dim, ctx.act_dim = env->action_space().dim;
  ctx.horizon = p.cfg.runner.horizon, ctx.gamma = 0.99, ctx.device = torch::kCPU;
  for (int k = 0; k < ctx.obs_dim; ++k) ctx.obs_mean.push_back(0.1f * float(k)), ctx.obs_std.push_back(1.0f + 0.05f * float(k));
  torch::manual_seed(init_seed);
  p.agent = find_agent(p.cfg.agent.name).make(*p.cfg.agent.params, ctx);
  p.bytes = export_agent_bytes(*p.agent, p.cfg, "test");
  return p;
}

// What the in-process agent answers for one observation after torch::manual_seed(seed).
std::vector<float> agent_chunk(Agent& agent, const std::vector<float>& obs, uint64_t seed) {
  torch::manual_seed(seed);
  const auto o = torch::from_blob(const_cast<float*>(obs.data()), {1, int64_t(obs.size())}).clone();
  const auto a = agent.act(o).contiguous();
  return std::vector<float>(a.data_ptr<float>(), a.data_ptr<float>() + a.numel());
}

double max_abs_diff(const google::protobuf::RepeatedField<float>& a, const std::vector<float>& b) {
  REQUIRE(size_t(a.size()) == b.size());
  double m = 0;
  for (size_t i = 0; i < b.size(); ++i) m = std::max(m, double(std::abs(a.Get(int(i)) - b[i])));
  return m;
}

std::vector<float> env_obs(const std::string& task, uint64_t seed) {
  auto env = make_task(task);
  std::vector<float> obs(static_cast<size_t>(env->observation_space().dim));
  env->reset(seed, obs.data());
  return obs;
}

ServerOptions local_options(const std::string& token = "", const std::string& episodes = "", double window_ms = 2) {
  ServerOptions o;
  o.cfg.listen = "127.0.0.1:0";
  o.cfg.batch_window_ms = window_ms;
  o.token = token;
  o.episodes_dir = episodes;
  return o;
}

std::string addr(const PolicyServer& s) { return "127.0.0.1:" + std::to_string(s.port()); }

fs::path temp_dir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("otql_serve_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

v1::Episode small_episode(int64_t od, int64_t ad, int64_t steps, uint64_t version = 0, bool demo = false) {
  v1::Episode e;
  for (int64_t t = 0; t < steps; ++t) {
    auto* s = e.add_steps();
    for (int64_t k = 0; k < od; ++k) s->add_state(float(t) + 0.01f * float(k));
    for (int64_t k = 0; k < ad; ++k) s->add_action(0.1f * float(k) - 0.05f);
    s->set_success(t == steps - 1);
  }
  for (int64_t k = 0; k < od; ++k) e.add_final_state(float(steps));
  e.set_policy_version(version);
  e.set_demo(demo);
  return e;
}

}  // namespace

TEST_CASE("serve: Act equals the in-process agent's act() for the same observation and seed", "[serve]") {
  for (const auto& overrides : std::vector<std::vector<std::string>>{
           {"agent.name=flow_bc", "agent.flow.nfe=4"},
           {"agent.name=otql", "agent.num_samples=4", "agent.critic.hidden=[16]", "agent.flow.nfe=3"},
           {"agent.name=fql", "agent.actor_hidden=[32]", "agent.critic.hidden=[16]"},
           {"agent.name=qc", "agent.num_samples=4", "agent.critic.hidden=[16]", "agent.flow.nfe=2"},
           {"agent.name=ewfm", "agent.critic.hidden=[16]", "agent.flow.nfe=2"},
           {"agent.name=dsrl", "agent.actor_hidden=[32]", "agent.critic.hidden=[16]", "agent.noise_critic.hidden=[16]"}})
  for (const std::string backend : {"torchscript", "agent"}) {
    INFO(overrides[0] << ", backend " << backend);
    auto p = make_policy(overrides, 3);
    // agent: a copy of the agent answers (OTQL through its fused no-grad path); torchscript: the export.
    auto served = backend == "agent" ? std::make_shared<const ServedPolicy>(copy_run_agent(p.cfg, *p.agent), p.cfg, 0, "test")
                                     : std::make_shared<const ServedPolicy>(p.bytes, 0, "test");
    CHECK(served->backend() == backend);
    PolicyServer server(local_options(), served);
    Client c(addr(server));
    v1::Spec spec;
    REQUIRE(c.spec(spec).ok());
    CHECK(spec.control_hz() == Approx(10.0));  // point maze: 5 physics steps of 0.02 s per action
    CHECK(spec.task() == "pointmaze-medium-task1");
    CHECK(spec.agent() == p.cfg.agent.name);
    CHECK(spec.horizon() == 4);
    CHECK(spec.cameras_size() == 0);
    CHECK_FALSE(spec.takes_instruction());
    for (uint64_t seed : {1u, 17u, 12345u}) {
      const auto obs = env_obs(p.cfg.task, seed);
      REQUIRE(int64_t(obs.size()) == int64_t(spec.state_dim()));
      v1::ActResponse r;
      REQUIRE(c.act(obs, seed, r).ok());
      CHECK(r.horizon() == 4);
      CHECK(int64_t(r.actions_size()) == int64_t(r.horizon() * r.action_dim()));
      CHECK(max_abs_diff(r.actions(), agent_chunk(*p.agent, obs, seed)) <= 1e-5);
      // The same seed again: the same chunk; without a seed: the server's own stream.
      v1::ActResponse again;
      REQUIRE(c.act(obs, seed, again).ok());
      CHECK(max_abs_diff(again.actions(), std::vector<float>(r.actions().begin(), r.actions().end())) == 0);
    }
  }
}

TEST_CASE("serve: concurrent requests are batched and each answer is its own request's", "[serve]") {
  auto p = make_policy({"agent.name=flow_bc", "agent.flow.nfe=4"}, 5);
  PolicyServer server(local_options("", "", 40), std::make_shared<const ServedPolicy>(p.bytes, 0, "test"));
  const int C = 8;
  std::vector<v1::ActResponse> out(C);
  std::vector<std::vector<float>> obs(C);
  std::vector<int> ok(C, 0);
  for (int i = 0; i < C; ++i) obs[size_t(i)] = env_obs(p.cfg.task, uint64_t(100 + i));
  std::vector<std::thread> th;
  std::vector<std::unique_ptr<Client>> clients;
  for (int i = 0; i < C; ++i) clients.push_back(std::make_unique<Client>(addr(server), "", true));
  for (auto& c : clients) {
    v1::Spec s;
    REQUIRE(c->spec(s).ok());
  }
  for (int i = 0; i < C; ++i)
    th.emplace_back([&, i] { ok[size_t(i)] = clients[size_t(i)]->act(obs[size_t(i)], uint64_t(7 + i), out[size_t(i)]).ok(); });
  for (auto& t : th) t.join();
  uint32_t max_batch = 0;
  for (int i = 0; i < C; ++i) {
    REQUIRE(ok[size_t(i)]);
    max_batch = std::max(max_batch, out[size_t(i)].batch_size());
    CHECK(max_abs_diff(out[size_t(i)].actions(), agent_chunk(*p.agent, obs[size_t(i)], uint64_t(7 + i))) <= 1e-5);
  }
  CHECK(max_batch > 1);  // 8 requests within a 40 ms window: at least two ran together
  CHECK(server.stats().batches < C);
}

TEST_CASE("serve: a token is required when set, bad requests get INVALID_ARGUMENT naming the field", "[serve]") {
  auto p = make_policy({"agent.name=flow_bc", "agent.flow.nfe=2"}, 1);
  PolicyServer server(local_options("s3cret"), std::make_shared<const ServedPolicy>(p.bytes, 0, "test"));
  const auto obs = env_obs(p.cfg.task, 1);
  v1::ActResponse r;
  v1::Spec spec;
  for (const std::string token : {"", "wrong", "s3cretX"}) {
    Client c(addr(server), token);
    const auto st = c.act(obs, 1, r);
    CHECK(st.error_code() == grpc::StatusCode::UNAUTHENTICATED);
    CHECK(c.spec(spec).error_code() == grpc::StatusCode::UNAUTHENTICATED);
    v1::EpisodeAck ack;
    CHECK(c.send_episode(small_episode(4, 2, 3), ack).error_code() == grpc::StatusCode::UNAUTHENTICATED);
  }
  Client c(addr(server), "s3cret");
  const auto bad = [&](const v1::ActRequest& req, const std::string& field) {
    v1::ActResponse out;
    const auto st = c.act(req, out);
    INFO(st.error_message());
    CHECK(st.error_code() == grpc::StatusCode::INVALID_ARGUMENT);
    CHECK(st.error_message().rfind(field, 0) == 0);
  };
  v1::ActRequest req;
  req.mutable_state()->Add(obs.begin(), obs.end() - 1);
  bad(req, "state: ");
  req.mutable_state()->Add(obs.back());
  req.mutable_state()->Add(1.0f);
  bad(req, "state: ");
  req.mutable_state()->RemoveLast();
  req.set_state(1, std::numeric_limits<float>::quiet_NaN());
  bad(req, "state[1]: not finite");
  req.set_state(1, std::numeric_limits<float>::infinity());
  bad(req, "state[1]: not finite");
  req.set_state(1, obs[1]);
  auto* im = req.add_images();
  im->set_height(8), im->set_width(8), im->set_channels(3), im->set_dtype("uint8"), im->set_data(std::string(192, '\0'));
  bad(req, "images: ");
  req.clear_images();
  req.set_instruction("open the microwave");
  bad(req, "instruction: ");
  req.clear_instruction();
  // The server keeps serving.
  REQUIRE(c.act(req, r).ok());
  CHECK(r.horizon() == 4);
  CHECK(r.actions_size() == int(r.horizon() * r.action_dim()));
}

TEST_CASE("serve: image and episode checks name the field (a camera policy's spec)", "[serve]") {
  PolicySpec spec;
  spec.state_dim = 3, spec.action_dim = 2, spec.cameras = {{"front", 4, 6, 3}, {"wrist", 2, 2, 3}};
  v1::ActRequest r;
  for (float x : {0.f, 1.f, 2.f}) r.add_state(x);
  CHECK(check_act_request(r, spec).rfind("images: 0 given", 0) == 0);
  auto* a = r.add_images();
  a->set_camera("front"), a->set_height(4), a->set_width(6), a->set_channels(3), a->set_dtype("uint8");
  a->set_data(std::string(72, 'x'));
  auto* b = r.add_images();
  b->set_camera("wrist"), b->set_height(2), b->set_width(2), b->set_channels(3), b->set_dtype("uint8");
  b->set_data(std::string(12, 'x'));
  CHECK(check_act_request(r, spec).empty());
  b->set_dtype("float32");
  CHECK(check_act_request(r, spec).rfind("images[1].dtype", 0) == 0);
  b->set_dtype("uint8");
  b->set_height(3);
  CHECK(check_act_request(r, spec).rfind("images[1]: 3x2x3", 0) == 0);
  b->set_height(2);
  b->set_data(std::string(11, 'x'));
  CHECK(check_act_request(r, spec).rfind("images[1].data: 11 bytes", 0) == 0);
  b->set_data(std::string(12, 'x'));
  a->set_camera("wrist");
  CHECK(check_act_request(r, spec).rfind("images[0].camera", 0) == 0);

  PolicySpec s2;
  s2.state_dim = 3, s2.action_dim = 2;
  TransitionData d;
  auto e = small_episode(3, 2, 5);
  CHECK(decode_episode(e, s2, d).empty());
  CHECK(d.n == 5);
  CHECK(d.next_observations[0] == d.observations[3]);  // row 0's successor is step 1's state
  CHECK(d.next_observations[4 * 3] == 5.0f);           // the last one is final_state
  CHECK(d.terminals[4] == 1);
  CHECK(d.rewards[0] == -1.0f);
  e.mutable_steps(2)->set_action(1, std::numeric_limits<float>::infinity());
  CHECK(decode_episode(e, s2, d).rfind("steps[2].action[1]: not finite", 0) == 0);
  e = small_episode(3, 2, 5);
  e.mutable_final_state()->RemoveLast();
  CHECK(decode_episode(e, s2, d).rfind("final_state: 2 values", 0) == 0);
  CHECK(decode_episode(v1::Episode{}, s2, d).rfind("steps: ", 0) == 0);
  e = small_episode(3, 2, 5);
  e.mutable_steps(2)->set_success(true);  // solved at step 2: the episode ends there
  CHECK(decode_episode(e, s2, d).empty());
  CHECK(d.n == 3);
  CHECK(d.episode_ends[2] == 1);
  CHECK(d.next_observations[2 * 3] == 3.0f);  // step 3's state, not final_state
}

TEST_CASE("serve: StreamAct answers in order, reports a bad request in-stream, survives a client hanging up", "[serve]") {
  auto p = make_policy({"agent.name=flow_bc", "agent.flow.nfe=2"}, 2);
  PolicyServer server(local_options(), std::make_shared<const ServedPolicy>(p.bytes, 0, "test"));
  Client c(addr(server));
  const auto obs = env_obs(p.cfg.task, 3);
  {
    auto ctx = c.context();
    auto stream = c.stub().StreamAct(ctx.get());
    const int N = 30;
    for (int i = 0; i < N; ++i) {
      v1::ActRequest r;
      if (i == 11) r.add_state(1.0f);  // wrong width
      else r.mutable_state()->Add(obs.begin(), obs.end());
      r.set_seed(uint64_t(i));
      r.set_request_id(uint64_t(1000 + i));
      REQUIRE(stream->Write(r));
    }
    stream->WritesDone();
    v1::ActResponse resp;
    int i = 0;
    while (stream->Read(&resp)) {
      CHECK(resp.request_id() == uint64_t(1000 + i));
      if (i == 11) {
        CHECK(resp.error().rfind("state: 1 values", 0) == 0);
      } else {
        CHECK(resp.error().empty());
        CHECK(max_abs_diff(resp.actions(), agent_chunk(*p.agent, obs, uint64_t(i))) <= 1e-5);
      }
      ++i;
    }
    CHECK(i == N);
    CHECK(stream->Finish().ok());
  }
  {  // hang up mid-stream with requests in flight
    auto ctx = c.context();
    auto stream = c.stub().StreamAct(ctx.get());
    for (int i = 0; i < 50; ++i) {
      v1::ActRequest r;
      r.mutable_state()->Add(obs.begin(), obs.end());
      stream->Write(r);
    }
    v1::ActResponse resp;
    stream->Read(&resp);
    ctx->TryCancel();
    stream->Finish();
  }
  v1::ActResponse r;
  REQUIRE(c.act(obs, 5, r).ok());
  CHECK(max_abs_diff(r.actions(), agent_chunk(*p.agent, obs, 5)) <= 1e-5);
}

TEST_CASE("serve: a hot swap under load: every chunk is wholly the old or the new policy's, as its version says", "[serve]") {
  auto a = make_policy({"agent.name=flow_bc", "agent.flow.nfe=3"}, 11);
  auto b = make_policy({"agent.name=flow_bc", "agent.flow.nfe=3"}, 12);
  const auto obs = env_obs(a.cfg.task, 9);
  const int S = 16;  // seeds: the expected chunks of each policy, computed in process
  std::vector<std::vector<float>> ea(S), eb(S);
  for (int s = 0; s < S; ++s) ea[size_t(s)] = agent_chunk(*a.agent, obs, uint64_t(s)), eb[size_t(s)] = agent_chunk(*b.agent, obs, uint64_t(s));
  REQUIRE(max_abs_diff(google::protobuf::RepeatedField<float>(ea[0].begin(), ea[0].end()), eb[0]) > 1e-3);
  PolicyServer server(local_options("", "", 1), std::make_shared<const ServedPolicy>(a.bytes, 0, "a"));
  std::atomic<bool> done{false};
  std::atomic<int64_t> checked{0}, mixed{0}, errors{0}, from_a{0}, from_b{0};
  std::vector<std::thread> th;
  for (int c = 0; c < 4; ++c)
    th.emplace_back([&, c] {
      Client cl(addr(server), "", true);
      for (int i = 0; !done; ++i) {
        const int s = (c * 5 + i) % S;
        v1::ActResponse r;
        if (!cl.act(obs, uint64_t(s), r).ok()) {
          ++errors;
          continue;
        }
        const bool even = r.policy_version() % 2 == 0;  // versions 0, 2, 4: a; 1, 3, 5: b
        const double d = max_abs_diff(r.actions(), even ? ea[size_t(s)] : eb[size_t(s)]);
        if (d > 1e-5) ++mixed;
        (even ? from_a : from_b)++;
        ++checked;
      }
    });
  for (uint64_t v = 1; v <= 40; ++v) {
    std::this_thread::sleep_for(std::chrono::milliseconds(15));
    server.swap(std::make_shared<const ServedPolicy>(v % 2 ? b.bytes : a.bytes, v, "swap"));
  }
  done = true;
  for (auto& t : th) t.join();
  INFO("checked " << checked << ", from a " << from_a << ", from b " << from_b);
  CHECK(errors == 0);
  CHECK(mixed == 0);
  CHECK(from_a > 0);
  CHECK(from_b > 0);
}

TEST_CASE("serve: SendEpisode stores durably in the dataset layout, refusals keep nothing", "[serve]") {
  auto p = make_policy({"agent.name=flow_bc", "agent.flow.nfe=2"}, 4);
  const auto dir = temp_dir("episodes");
  const auto store_dir = (dir / "episodes").string();
  auto served = std::make_shared<const ServedPolicy>(p.bytes, 0, "test");
  const int64_t od = served->spec().state_dim, ad = served->spec().action_dim;
  {
    PolicyServer server(local_options("", store_dir), served);
    Client c(addr(server));
    v1::EpisodeAck ack;
    REQUIRE(c.send_episode(small_episode(od, ad, 7, 0, true), ack).ok());
    CHECK(ack.episode_id() == 0);
    REQUIRE(c.send_episode(small_episode(od, ad, 3, 0), ack).ok());
    CHECK(ack.episode_id() == 1);
    CHECK(ack.stored_episodes() == 2);
    auto e = small_episode(od, ad, 3);
    e.mutable_steps(1)->mutable_state()->RemoveLast();
    auto st = c.send_episode(e, ack);
    CHECK(st.error_code() == grpc::StatusCode::INVALID_ARGUMENT);
    CHECK(st.error_message().rfind("steps[1].state: ", 0) == 0);
    st = c.send_episode(small_episode(od, ad, 3, 5), ack);
    CHECK(st.error_code() == grpc::StatusCode::INVALID_ARGUMENT);
    CHECK(st.error_message().rfind("policy_version: 5 was never served", 0) == 0);
    v1::Spec spec;
    REQUIRE(c.spec(spec).ok());
    CHECK(spec.stored_episodes() == 2);
  }
  // Read back as the dataset layout, with the version records.
  EpisodeStore store(store_dir, od, ad);
  REQUIRE(store.size() == 2);
  std::string version;
  bool demo = false;
  auto d = store.read(0, &version, &demo);
  CHECK(d.n == 7);
  CHECK(demo);
  CHECK(version == "0");
  CHECK(d.observations[size_t(od)] == 1.0f);
  CHECK(d.episode_ends[6] == 1);
  CHECK(d.terminals[6] == 1);
  d = store.read(1, &version, &demo);
  CHECK(d.n == 3);
  CHECK_FALSE(demo);
  // A leftover of a killed writer is removed on open; the count stops at the first gap.
  { std::ofstream(store_dir + "/ep_2.h5.part") << "half"; }
  EpisodeStore again(store_dir, od, ad);
  CHECK(again.size() == 2);
  CHECK_FALSE(fs::exists(store_dir + "/ep_2.h5.part"));
  fs::remove_all(dir);
}

TEST_CASE("serve: an episode that cannot be written (file size limit) is refused with nothing left behind", "[serve]") {
  auto p = make_policy({"agent.name=flow_bc", "agent.flow.nfe=2"}, 4);
  const auto dir = temp_dir("efbig");
  auto served = std::make_shared<const ServedPolicy>(p.bytes, 0, "test");
  const int64_t od = served->spec().state_dim, ad = served->spec().action_dim;
  PolicyServer server(local_options("", dir.string()), served);
  Client c(addr(server));
  v1::EpisodeAck ack;
  REQUIRE(c.send_episode(small_episode(od, ad, 5), ack).ok());
  // Writes past 64 KiB fail with EFBIG (SIGXFSZ ignored), as a full disk fails them with ENOSPC.
  const auto old_handler = ::signal(SIGXFSZ, SIG_IGN);
  rlimit old{};
  getrlimit(RLIMIT_FSIZE, &old);
  rlimit lim = old;
  lim.rlim_cur = 64 << 10;
  REQUIRE(setrlimit(RLIMIT_FSIZE, &lim) == 0);
  const auto st = c.send_episode(small_episode(od, ad, 20000), ack);
  setrlimit(RLIMIT_FSIZE, &old);
  ::signal(SIGXFSZ, old_handler);
  INFO(st.error_message());
  CHECK(st.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED);
  CHECK(st.error_message().find("not stored") != std::string::npos);
  std::vector<std::string> files;
  for (const auto& f : fs::directory_iterator(dir)) files.push_back(f.path().filename().string());
  CHECK(files == std::vector<std::string>{"ep_0.h5"});
  // The store goes on where it was.
  REQUIRE(c.send_episode(small_episode(od, ad, 4), ack).ok());
  CHECK(ack.episode_id() == 1);
  fs::remove_all(dir);
}

TEST_CASE("serve: the request decoder survives random and truncated messages", "[serve][fuzz]") {
  // Random bytes in string fields make protobuf log "invalid UTF-8" per message: silenced here.
  const auto old_handler = google::protobuf::SetLogHandler([](google::protobuf::LogLevel, const char*, int, const std::string&) {});
  PolicySpec spec;
  spec.state_dim = 4, spec.action_dim = 2, spec.cameras = {{"front", 2, 2, 3}};
  // Seeds: valid messages, then every truncation and random byte flips of their encodings.
  v1::ActRequest good;
  for (int k = 0; k < 4; ++k) good.add_state(float(k));
  auto* im = good.add_images();
  im->set_camera("front"), im->set_height(2), im->set_width(2), im->set_channels(3), im->set_dtype("uint8");
  im->set_data(std::string(12, 'a'));
  good.set_seed(3);
  REQUIRE(check_act_request(good, spec).empty());
  v1::Episode ep = small_episode(4, 2, 3);
  *ep.mutable_steps(0)->add_images() = *im;
  *ep.mutable_steps(1)->add_images() = *im;
  *ep.mutable_steps(2)->add_images() = *im;
  *ep.add_final_images() = *im;
  TransitionData d;
  REQUIRE(decode_episode(ep, spec, d).empty());
  std::mt19937 rng(42);
  int64_t parsed = 0, refused = 0;
  for (const std::string& seed : {good.SerializeAsString(), ep.SerializeAsString()}) {
    for (size_t cut = 0; cut <= seed.size(); ++cut) {
      const std::string b = seed.substr(0, cut);
      v1::ActRequest r;
      if (r.ParseFromString(b)) ++parsed, refused += !check_act_request(r, spec).empty();
      v1::Episode e;
      if (e.ParseFromString(b)) ++parsed, refused += !decode_episode(e, spec, d).empty();
    }
    for (int i = 0; i < 20000; ++i) {
      std::string b = seed;
      const int flips = 1 + int(rng() % 8);
      for (int f = 0; f < flips; ++f) b[rng() % b.size()] = char(rng() & 0xff);
      if (rng() % 4 == 0) b.resize(rng() % (b.size() + 1));
      v1::ActRequest r;
      if (r.ParseFromString(b)) ++parsed, refused += !check_act_request(r, spec).empty();
      v1::Episode e;
      if (e.ParseFromString(b)) ++parsed, refused += !decode_episode(e, spec, d).empty();
    }
  }
  for (int i = 0; i < 20000; ++i) {  // plain random bytes
    std::string b(rng() % 300, '\0');
    for (auto& ch : b) ch = char(rng() & 0xff);
    v1::ActRequest r;
    if (r.ParseFromString(b)) ++parsed, refused += !check_act_request(r, spec).empty();
    v1::Episode e;
    if (e.ParseFromString(b)) ++parsed, refused += !decode_episode(e, spec, d).empty();
  }
  google::protobuf::SetLogHandler(old_handler);
  INFO(parsed << " parsed, " << refused << " refused");
  CHECK(parsed > 1000);
  CHECK(refused > 100);
}

TEST_CASE("serve: a VLA policy takes frames and an instruction; its episodes keep their frames", "[serve][vla]") {
  // A tiny backbone file (random weights) for 16x16 frames of the front camera.
  const auto dir = temp_dir("vla");
  const std::string bb = (dir / "backbone.pt").string();
  {
    VLAEncoderConfig e;
    e.image_size = 16, e.cameras = 1, e.patch = 8, e.d_model = 32, e.heads = 2, e.layers = 1, e.max_words = 6;
    e.state_dim = 32;
    torch::manual_seed(2);
    const auto vocab = Vocabulary::from_sentences({"open the microwave door", "stack the blue cube"});
    VLAEncoder enc(e, vocab.size());
    save_vla_backbone(bb, enc, vocab);
  }
  const auto cfg = load_config<TrainConfig>(
      "", {"task=open-microwave", "obs_mode=pixels", "image_size=16", "cameras=[front]", "vla.backbone=" + bb,
           "runner.horizon=3", "agent.name=otql", "agent.flow.architecture=action_head", "agent.flow.head.d_model=16",
           "agent.flow.head.heads=2", "agent.flow.head.layers=2", "agent.flow.head.token_dim=32", "agent.flow.nfe=2",
           "agent.num_samples=2", "agent.num_value_samples=2", "agent.critic.hidden=[32]"});
  auto env = make_task(cfg.task);
  env->enable_pixels(16, {"front"});
  AgentContext ctx;
  ctx.obs_dim = env->observation_space().dim, ctx.act_dim = env->action_space().dim, ctx.horizon = 3;
  ctx.obs_mean.assign(size_t(ctx.obs_dim), 0.f), ctx.obs_std.assign(size_t(ctx.obs_dim), 1.f);
  torch::manual_seed(5);
  auto agent = make_run_agent(cfg, *env, ctx, *cfg.agent.params);
  auto served = std::make_shared<const ServedPolicy>(copy_run_agent(cfg, *agent), cfg, 0, "vla");
  const auto store_dir = (dir / "episodes").string();
  PolicyServer server(local_options("", store_dir), served);
  Client c(addr(server));
  v1::Spec spec;
  REQUIRE(c.spec(spec).ok());
  REQUIRE(spec.cameras_size() == 1);
  CHECK(spec.cameras(0).name() == "front");
  CHECK(spec.cameras(0).height() == 16);
  CHECK(spec.takes_instruction());
  CHECK(spec.control_hz() == Approx(10.0));  // open-microwave: 10 Hz

  const int64_t od = ctx.obs_dim, ad = ctx.act_dim;
  std::vector<float> obs(static_cast<size_t>(od));
  env->reset(3, obs.data());
  std::string frame(size_t(env->image_bytes()), '\0');
  env->write_image(reinterpret_cast<uint8_t*>(frame.data()));
  const auto image = [&](const std::string& bytes, uint32_t S = 16) {
    v1::Image im;
    im.set_camera("front"), im.set_height(S), im.set_width(S), im.set_channels(3), im.set_dtype("uint8");
    im.set_data(bytes);
    return im;
  };
  v1::ActRequest req;
  req.mutable_state()->Add(obs.begin(), obs.end());
  *req.add_images() = image(frame);
  req.set_seed(11);
  v1::ActResponse r;
  REQUIRE(c.act(req, r).ok());
  REQUIRE(int64_t(r.actions_size()) == 3 * ad);
  // The in-process agent on the same state and frames after torch::manual_seed(seed).
  torch::manual_seed(11);
  const auto o = torch::from_blob(obs.data(), {1, od}).clone();
  const auto f = torch::from_blob(frame.data(), {1, int64_t(frame.size())}, torch::kUInt8).clone();
  const auto a = agent->act_with_images(o, f).contiguous();
  CHECK(max_abs_diff(r.actions(), std::vector<float>(a.data_ptr<float>(), a.data_ptr<float>() + a.numel())) <= 1e-5);
  const std::vector<float> plain(r.actions().begin(), r.actions().end());
  // Another instruction changes the chunk; the task's own instruction is what no instruction means.
  v1::ActResponse other, own;
  req.set_instruction("stack the blue cube");
  REQUIRE(c.act(req, other).ok());
  CHECK(max_abs_diff(other.actions(), plain) > 1e-4);
  req.set_instruction(dynamic_cast<manip::ManipEnv&>(*env).instruction());
  REQUIRE(c.act(req, own).ok());
  CHECK(max_abs_diff(own.actions(), plain) <= 1e-6);
  // Other frames change it too.
  std::string dark(frame.size(), '\0');
  v1::ActRequest req2 = req;
  req2.clear_instruction();
  *req2.mutable_images(0) = image(dark);
  v1::ActResponse r2;
  REQUIRE(c.act(req2, r2).ok());
  CHECK(max_abs_diff(r2.actions(), plain) > 1e-4);
  // Bad frames are refused by field.
  v1::ActRequest bad = req2;
  bad.clear_images();
  auto st = c.act(bad, r2);
  CHECK(st.error_code() == grpc::StatusCode::INVALID_ARGUMENT);
  CHECK(st.error_message().rfind("images: 0 given", 0) == 0);
  *bad.add_images() = image(std::string(8 * 8 * 3, 'x'), 8);
  st = c.act(bad, r2);
  CHECK(st.error_code() == grpc::StatusCode::INVALID_ARGUMENT);
  CHECK(st.error_message().rfind("images[0]: 8x8x3; camera 'front' gives 16x16x3", 0) == 0);

  // An episode with frames: stored with them (next_images shifted by one, final_images last).
  v1::Episode ep;
  std::vector<std::string> frames;
  for (int t = 0; t < 3; ++t) {
    auto* s = ep.add_steps();
    s->mutable_state()->Add(obs.begin(), obs.end());
    for (int64_t k = 0; k < ad; ++k) s->add_action(0.1f);
    frames.push_back(std::string(frame.size(), char(10 + t)));
    *s->add_images() = image(frames.back());
  }
  ep.mutable_final_state()->Add(obs.begin(), obs.end());
  v1::EpisodeAck ack;
  st = c.send_episode(ep, ack);
  CHECK(st.error_code() == grpc::StatusCode::INVALID_ARGUMENT);
  CHECK(st.error_message().rfind("final_images: 0 given", 0) == 0);
  *ep.add_final_images() = image(std::string(frame.size(), char(99)));
  REQUIRE(c.send_episode(ep, ack).ok());
  EpisodeStore store(store_dir, od, ad);
  const auto d = store.read(int64_t(ack.episode_id()));
  REQUIRE(d.images.size() == 1);
  CHECK(d.image_size == 16);
  CHECK(d.cameras == std::vector<std::string>{"front"});
  const size_t fb = frame.size();
  REQUIRE(d.images[0].size() == 3 * fb);
  REQUIRE(d.next_images[0].size() == 3 * fb);
  CHECK(d.images[0][0] == 10);
  CHECK(d.images[0][2 * fb] == 12);
  CHECK(d.next_images[0][0] == 11);
  CHECK(d.next_images[0][2 * fb] == 99);
  server.shutdown(1);
  fs::remove_all(dir);
}

TEST_CASE("serve: a message over serve.max_message_mb is RESOURCE_EXHAUSTED and the server goes on", "[serve]") {
  auto p = make_policy({"agent.name=flow_bc", "agent.flow.nfe=2"}, 4);
  auto opt = local_options();
  opt.cfg.max_message_mb = 1;
  PolicyServer server(opt, std::make_shared<const ServedPolicy>(p.bytes, 0, "test"));
  Client c(addr(server));
  v1::ActRequest big;
  for (float x : env_obs(p.cfg.task, 1)) big.add_state(x);
  auto* im = big.add_images();
  im->set_camera("front"), im->set_height(1024), im->set_width(1024), im->set_channels(3), im->set_dtype("uint8");
  im->set_data(std::string(1024 * 1024 * 3, 'x'));  // 3 MiB > 1 MiB
  v1::ActResponse r;
  const auto st = c.act(big, r);
  INFO(st.error_message());
  CHECK(st.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED);
  // The next, well-formed request is answered.
  REQUIRE(c.act(env_obs(p.cfg.task, 2), 3, r).ok());
  CHECK(int64_t(r.actions_size()) == int64_t(r.horizon() * r.action_dim()));
}

TEST_CASE("serve: the served copy of an agent is its own (training the source changes nothing) and leaves the RNG", "[serve]") {
  auto p = make_policy({"agent.name=otql", "agent.num_samples=3", "agent.critic.hidden=[16]", "agent.flow.nfe=2"}, 6);
  torch::manual_seed(21);
  const auto before = torch::randn({4});
  torch::manual_seed(21);
  auto served = std::make_shared<const ServedPolicy>(copy_run_agent(p.cfg, *p.agent), p.cfg, 0, "copy");
  CHECK(torch::equal(torch::randn({4}), before));  // building the copy drew nothing from the CPU stream
  const auto obs = env_obs(p.cfg.task, 5);
  const auto o = torch::from_blob(const_cast<float*>(obs.data()), {1, int64_t(obs.size())}).clone();
  auto gen = at::detail::createCPUGenerator(0);
  const auto a = served->act(o, {std::optional<uint64_t>(8)}, gen).clone();
  {
    torch::NoGradGuard g;
    for (auto& t : p.agent->model().parameters()) t.add_(0.5);
    // As an update would: the update counter moves, so the source's fused snapshot is rebuilt.
    for (auto& kv : p.agent->model().named_buffers(true))
      if (kv.key() == "updates" || kv.key().size() > 8 && kv.key().compare(kv.key().size() - 8, 8, ".updates") == 0) kv.value().add_(1);
  }
  const auto b = served->act(o, {std::optional<uint64_t>(8)}, gen);
  CHECK(torch::equal(a, b));
  CHECK(max_abs_diff(google::protobuf::RepeatedField<float>(a.data_ptr<float>(), a.data_ptr<float>() + a.numel()),
                     agent_chunk(*p.agent, obs, 8)) > 1e-4);  // the source did change
}

namespace {
// The bytes of a TorchScript module with the attributes `otql export` writes (pointmaze: obs 2,
// act 2, H 4) and the given forward body (obs, noise in scope).
std::string fake_policy(const std::string& forward_body) {
  torch::jit::Module m("FakePolicy");
  m.register_attribute("format_version", c10::IntType::get(), int64_t(1));
  m.register_attribute("obs_dim", c10::IntType::get(), int64_t(2));
  m.register_attribute("act_dim", c10::IntType::get(), int64_t(2));
  m.register_attribute("horizon", c10::IntType::get(), int64_t(4));
  m.register_attribute("num_samples", c10::IntType::get(), int64_t(1));
  m.register_attribute("noise_dim", c10::IntType::get(), int64_t(8));
  m.register_attribute("task", c10::StringType::get(), std::string("pointmaze-medium-task1"));
  m.register_attribute("agent", c10::StringType::get(), std::string("fake"));
  m.define("def forward(self, obs: Tensor, noise: Tensor) -> Tensor:\n    " + forward_body + "\n");
  std::ostringstream out;
  m.save(out);
  return out.str();
}
}  // namespace

TEST_CASE("serve: a TorchScript policy's outputs are checked (shape, dtype, finite) and clipped; never over-read",
          "[serve]") {
  // Refused at load (the probe on zeros), naming what is wrong. The short output once made the
  // batcher read past the tensor (scripts/test.sh --sanitize runs this under ASan).
  CHECK_THROWS_WITH(ServedPolicy(fake_policy("return torch.zeros([obs.size(0), 7])"), 0, "short.pt"),
                    Catch::Contains("short.pt") && Catch::Contains("not [1, 4, 2]"));
  CHECK_THROWS_WITH(ServedPolicy(fake_policy("return torch.zeros([obs.size(0), 4, 2]) + float('nan')"), 0, "nan.pt"),
                    Catch::Contains("not finite"));
  CHECK_THROWS_WITH(ServedPolicy(fake_policy("return torch.zeros([obs.size(0), 4, 2]).long()"), 0, "int.pt"),
                    Catch::Contains("not floats"));
  // Right for one row, wrong for a batch: PolicyFailure at that batch, no read past the output.
  const ServedPolicy one_row(fake_policy("return torch.zeros([1, 4, 2])"), 0, "one_row.pt");
  auto gen = at::detail::createCPUGenerator(1);
  const std::vector<std::optional<uint64_t>> seeds(3);
  CHECK_THROWS_AS(one_row.act(torch::zeros({3, 2}), seeds, gen), PolicyFailure);
  // Out of bounds: clipped to the task's [-1, 1], and counted.
  const ServedPolicy huge(fake_policy("return torch.zeros([obs.size(0), 4, 2]) + 1e6"), 0, "huge.pt");
  CHECK(huge.spec().action_low == std::vector<float>{-1.f, -1.f});
  const auto a = huge.act(torch::zeros({3, 2}), seeds, gen);
  CHECK(a.max().item<float>() == 1.f);
  CHECK(huge.clipped_values() == 1 * 4 * 2 + 3 * 4 * 2);  // the probe's 8 and this batch's 24
}

TEST_CASE("serve: an episode cut at its success checks the successor state it keeps", "[serve]") {
  // Found by tests/fuzz/fuzz_episode_store.cpp: the state after the successful step became
  // next_observations unchecked, so a wrong width made that array short.
  PolicySpec sp;
  sp.state_dim = 4, sp.action_dim = 2, sp.task = "t", sp.agent = "a";
  sp.action_low = {-1.f, -1.f}, sp.action_high = {1.f, 1.f};
  v1::Episode ep;
  for (int t = 0; t < 4; ++t) {
    auto* s = ep.add_steps();
    const std::vector<float> state(4, float(t)), action(2, 0.5f);
    if (t != 3) s->mutable_state()->Add(state.begin(), state.end());  // step 3 (after the success) has none
    s->mutable_action()->Add(action.begin(), action.end());
    s->set_success(t == 2);
  }
  const std::vector<float> fin(4, 9.f), three(4, 3.f);
  ep.mutable_final_state()->Add(fin.begin(), fin.end());
  TransitionData d;
  CHECK(decode_episode(ep, sp, d).rfind("steps[3].state: 0 values", 0) == 0);
  ep.mutable_steps(3)->mutable_state()->Add(three.begin(), three.end());  // with it, the cut episode is whole
  REQUIRE(decode_episode(ep, sp, d).empty());
  CHECK(d.n == 3);
  CHECK(d.next_observations.size() == d.observations.size());
  CHECK(d.next_observations.back() == 3.f);
}
