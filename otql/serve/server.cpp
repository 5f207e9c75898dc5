#include "otql/serve/server.h"

#include <ATen/CPUGeneratorImpl.h>
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "otql/core/errors.h"
#include "otql/core/files.h"
#include "otql/runner/export_policy.h"
#include "otql/serve/decode.h"
#include "otql_policy.grpc.pb.h"

namespace otql::serve {

namespace {

using Clock = std::chrono::steady_clock;

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto k = size_t(std::min<double>(double(v.size() - 1), std::floor(q * double(v.size() - 1) + 0.5)));
  return v[k];
}

// Compares without an early exit (the token is a secret).
// 127.0.0.1, localhost, [::1] and other 127.x addresses: reachable from this machine only.
bool loopback_address(const std::string& listen) {
  std::string host = listen.substr(0, listen.rfind(':'));
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0 || host.rfind("unix", 0) == 0;
}

bool same_secret(const std::string& a, const grpc::string_ref& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b.data()[i]);
  return diff == 0;
}

}  // namespace

// ---- Batcher -------------------------------------------------------------------------------

Batcher::Batcher(PolicyHolder& holder, const ServeConfig& cfg, uint64_t seed)
    : holder_(holder), cfg_(cfg), gen_(at::detail::createCPUGenerator(seed)), t0_(Clock::now()) {
  if (!cfg_.request_log.empty()) {
    request_log_.open(cfg_.request_log, std::ios::app);
    if (!request_log_) throw IoError("serve.request_log: " + cfg_.request_log + ": cannot open for writing");
    std::error_code ec;
    request_log_bytes_ = int64_t(std::filesystem::file_size(cfg_.request_log, ec));
    if (request_log_bytes_ == 0) log_request("time_s,queue_ms,inference_ms,latency_ms,batch_size,policy_version\n");
  }
  thread_ = std::thread([this] { loop(); });
}

Batcher::~Batcher() { stop(); }

// One line of the request log; beyond serve.request_log_max_mb the file becomes <file>.1 (one
// old file kept) and a new one starts, so the log never grows without bound.
void Batcher::log_request(const std::string& line) {
  if (request_log_bytes_ + int64_t(line.size()) > (cfg_.request_log_max_mb << 20)) {
    request_log_.close();
    std::error_code ec;
    std::filesystem::rename(cfg_.request_log, cfg_.request_log + ".1", ec);
    request_log_.open(cfg_.request_log, std::ios::trunc);
    request_log_bytes_ = 0;
    if (!request_log_) return;  // a log that cannot be reopened is given up, not the server
    const std::string header = "time_s,queue_ms,inference_ms,latency_ms,batch_size,policy_version\n";
    request_log_ << header;
    request_log_bytes_ += int64_t(header.size());
  }
  request_log_ << line;
  request_log_bytes_ += int64_t(line.size());
}

// Peers with a request within serve.adaptive_idle_ms of `now` (old entries are forgotten, so
// the map holds at most the recently active peers).
int64_t Batcher::active_peers(Clock::time_point now) {
  const auto idle = std::chrono::microseconds(int64_t(cfg_.adaptive_idle_ms * 1000));
  int64_t n = 0;
  for (auto it = peers_.begin(); it != peers_.end();) {
    if (now - it->second > idle) {
      it = peers_.erase(it);
    } else {
      ++n, ++it;
    }
  }
  return n;
}

void Batcher::stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::future<Answer> Batcher::submit(std::vector<float> state, std::optional<uint64_t> seed, std::string frames,
                                    std::string instruction, const std::string& peer, CancelFlag cancel) {
  // Tokenized here, on the request's own thread, not on the batcher's (a long instruction
  // holds up only its sender; decode.h caps its length).
  torch::Tensor words;
  if (const auto p = holder_.get(); p && p->spec().instruction) words = p->encode_instruction(instruction);
  Job j{std::move(state), seed, std::move(frames), std::move(words), Clock::now(), {}, std::move(cancel)};
  auto f = j.done.get_future();
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stop_) {
      Answer a;
      a.error = "the server is shutting down";
      a.failure = Answer::Failure::unavailable;
      j.done.set_value(a);
      return f;
    }
    if (peers_.size() < 4096 || peers_.count(peer)) peers_[peer] = j.arrived;
    q_.push_back(std::move(j));
  }
  cv_.notify_all();
  return f;
}

Batcher::Stats Batcher::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

void Batcher::loop() {
  const auto window = std::chrono::microseconds(int64_t(std::llround(cfg_.batch_window_ms * 1000)));
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    cv_.wait(lock, [&] { return stop_ || !q_.empty(); });
    if (q_.empty()) break;  // stop_ with nothing left
    // One active client: its request runs at once (a window would only add latency).
    const bool alone = cfg_.adaptive_window && active_peers(Clock::now()) <= 1;
    const auto deadline = alone ? Clock::now() : q_.front().arrived + window;
    while (!stop_ && int64_t(q_.size()) < cfg_.max_batch && Clock::now() < deadline) cv_.wait_until(lock, deadline);
    std::vector<Job> jobs;
    while (!q_.empty() && int64_t(jobs.size()) < cfg_.max_batch) {
      if (q_.front().cancel && q_.front().cancel->load()) {  // its caller has gone: dropped
        Answer a;
        a.error = "cancelled", a.failure = Answer::Failure::cancelled;
        q_.front().done.set_value(a);
        q_.pop_front();
        ++stats_.dropped;
        continue;
      }
      jobs.push_back(std::move(q_.front()));
      q_.pop_front();
    }
    if (jobs.empty()) continue;
    lock.unlock();
    run(jobs);
    lock.lock();
  }
}

void Batcher::run(std::vector<Job>& jobs) {
  const auto start = Clock::now();
  const auto policy = holder_.get();  // one policy for the whole batch
  const int64_t B = int64_t(jobs.size());
  std::vector<Answer> out(static_cast<size_t>(B));
  try {
    if (!policy) {
      for (auto& o : out) o.error = "no policy is being served yet", o.failure = Answer::Failure::unavailable;
      throw std::runtime_error("no policy is being served yet");
    }
    const auto& sp = policy->spec();
    auto obs = torch::empty({B, sp.state_dim});
    int64_t frame_bytes = 0;
    for (const auto& c : sp.cameras) frame_bytes += c.height * c.width * c.channels;
    torch::Tensor images = frame_bytes ? torch::empty({B, frame_bytes}, torch::kUInt8) : torch::Tensor();
    std::vector<std::optional<uint64_t>> seeds;
    std::vector<torch::Tensor> words;
    for (int64_t i = 0; i < B; ++i) {
      const auto& j = jobs[size_t(i)];
      // Checked against this spec before queueing; a swap keeps widths and cameras.
      if (int64_t(j.state.size()) != sp.state_dim || int64_t(j.frames.size()) != frame_bytes)
        throw std::runtime_error("the observation layout changed under a hot swap");
      std::memcpy(obs[i].data_ptr<float>(), j.state.data(), j.state.size() * sizeof(float));
      if (frame_bytes) std::memcpy(images[i].data_ptr<uint8_t>(), j.frames.data(), j.frames.size());
      seeds.push_back(j.seed);
      if (sp.instruction)  // a job queued before a swap to an instruction policy: the policy's own
        words.push_back(j.words.defined() ? j.words : policy->encode_instruction(""));
    }
    const int64_t clipped_before = policy->clipped_values();
    const auto a = policy->act(obs, images, words.empty() ? torch::Tensor() : torch::cat(words, 0), seeds, gen_);  // checked: [B, H, da], finite, clipped
    // Logged when the total reaches 1, 10, 100, ... (a policy that always clips must not flood the log).
    if (const int64_t total = policy->clipped_values(); total > clipped_before) {
      int64_t decade = 1;
      while (decade <= clipped_before) decade *= 10;
      if (total >= decade)
        spdlog::warn("serve: {} action values outside the action bounds clipped so far (this batch of {}: {})", total, B,
                     total - clipped_before);
    }
    const auto end = Clock::now();
    const int64_t W = sp.horizon * sp.action_dim;
    const float* p = a.data_ptr<float>();
    for (int64_t i = 0; i < B; ++i) {
      auto& o = out[size_t(i)];
      o.actions.assign(p + i * W, p + (i + 1) * W);
      o.version = policy->version();
      o.inference_ms = ms_between(start, end);
      o.queue_ms = ms_between(jobs[size_t(i)].arrived, start);
      o.batch_size = B, o.horizon = sp.horizon, o.action_dim = sp.action_dim;
    }
  } catch (const std::exception& e) {
    const std::string msg = dynamic_cast<const c10::Error*>(&e) ? static_cast<const c10::Error&>(e).what_without_backtrace() : e.what();
    for (auto& o : out) {
      if (o.failure == Answer::Failure::none) o.failure = Answer::Failure::internal, o.error = "the policy failed: " + msg;
      o.batch_size = B;
    }
    if (out.front().failure == Answer::Failure::internal) spdlog::error("serve: {}", out.front().error);
  }
  const double now_s = std::chrono::duration<double>(Clock::now() - t0_).count();
  for (int64_t i = 0; i < B; ++i) {
    const auto& o = out[size_t(i)];
    if (request_log_.is_open())
      log_request(fmt::format("{:.6f},{:.4f},{:.4f},{:.4f},{},{}\n", now_s, o.queue_ms, o.inference_ms,
                              o.queue_ms + o.inference_ms, B, o.version));
    window_latency_.push_back(o.queue_ms + o.inference_ms);
    window_batch_.push_back(double(B));
    jobs[size_t(i)].done.set_value(out[size_t(i)]);
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    stats_.requests += B, stats_.batches += 1, stats_.max_batch = std::max(stats_.max_batch, B);
  }
  if (int64_t(window_latency_.size()) >= cfg_.log_every) log_summary();
}

void Batcher::log_summary() {
  double mean_b = 0;
  for (double b : window_batch_) mean_b += b / double(window_batch_.size());
  spdlog::info("serve: {} requests, server latency p50 {:.2f} ms p99 {:.2f} ms, batch size mean {:.1f} max {:.0f}",
               window_latency_.size(), percentile(window_latency_, 0.5), percentile(window_latency_, 0.99), mean_b,
               *std::max_element(window_batch_.begin(), window_batch_.end()));
  if (request_log_.is_open()) request_log_.flush();
  window_latency_.clear(), window_batch_.clear();
}

// ---- the gRPC service ------------------------------------------------------------------------

class PolicyServer::Service final : public v1::Policy::Service {
 public:
  Service(PolicyServer& s) : s_(s) {}

  grpc::Status GetSpec(grpc::ServerContext* ctx, const v1::SpecRequest*, v1::Spec* out) override {
    if (auto st = auth(ctx); !st.ok()) return st;
    const auto p = s_.holder_.get();
    if (!p) return {grpc::StatusCode::UNAVAILABLE, "no policy is being served yet (the trainer is starting)"};
    const auto& sp = p->spec();
    out->set_state_dim(uint32_t(sp.state_dim));
    for (const auto& c : sp.cameras) {
      auto* cam = out->add_cameras();
      cam->set_name(c.name), cam->set_height(uint32_t(c.height)), cam->set_width(uint32_t(c.width));
      cam->set_channels(uint32_t(c.channels)), cam->set_dtype("uint8");
    }
    out->set_takes_instruction(sp.instruction);
    out->set_action_dim(uint32_t(sp.action_dim));
    out->set_horizon(uint32_t(sp.horizon));
    out->set_control_hz(sp.control_hz);
    out->set_task(sp.task);
    out->set_agent(sp.agent);
    out->set_policy_version(p->version());
    out->set_max_batch(uint32_t(s_.opt_.cfg.max_batch));
    out->set_batch_window_ms(s_.opt_.cfg.batch_window_ms);
    out->set_max_message_bytes(uint64_t(s_.opt_.cfg.max_message_mb) << 20);
    out->set_stored_episodes(s_.store_ ? uint64_t(s_.store_->size()) : 0);
    out->set_policy_source(sp.source);
    out->mutable_action_low()->Add(sp.action_low.begin(), sp.action_low.end());
    out->mutable_action_high()->Add(sp.action_high.begin(), sp.action_high.end());
    out->set_rounds(s_.opt_.rounds);
    out->set_stores_episodes(s_.store_ != nullptr);
    out->set_max_instruction_bytes(uint32_t(kMaxInstructionBytes));
    return grpc::Status::OK;
  }

  grpc::Status Act(grpc::ServerContext* ctx, const v1::ActRequest* req, v1::ActResponse* out) override {
    if (auto st = auth(ctx); !st.ok()) return st;
    if (!s_.holder_.get()) return {grpc::StatusCode::UNAVAILABLE, "no policy is being served yet"};
    auto cancel = std::make_shared<std::atomic<bool>>(false);
    auto f = submit(*req, ctx->peer(), cancel);
    if (!f) return {grpc::StatusCode::INVALID_ARGUMENT, f.error};
    // A caller that gives up (deadline, cancel) has its queued request dropped.
    while (f.future.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready)
      if (ctx->IsCancelled()) cancel->store(true);
    const auto a = f.future.get();
    if (!a.error.empty()) return {status_of(a.failure), a.error};
    fill(a, req->request_id(), *out);
    return grpc::Status::OK;
  }

  grpc::Status StreamAct(grpc::ServerContext* ctx,
                         grpc::ServerReaderWriter<v1::ActResponse, v1::ActRequest>* stream) override {
    if (auto st = auth(ctx); !st.ok()) return st;
    // At most serve.max_streams at once: each holds two threads.
    struct StreamSlot {
      std::atomic<int64_t>& n;
      ~StreamSlot() { --n; }
    } slot{s_.streams_};
    if (++s_.streams_ > s_.opt_.cfg.max_streams)
      return {grpc::StatusCode::RESOURCE_EXHAUSTED, "serve.max_streams: " + std::to_string(s_.opt_.cfg.max_streams) +
                                                        " streams are open already; try again later"};
    // The reader (this thread) queues; the writer answers in request order as batches finish.
    // At most serve.max_inflight_per_stream requests are unanswered: beyond that the reader
    // waits, so a client that does not read its answers stops being read (gRPC's flow control
    // then holds its sends) instead of growing the server's memory.
    struct Pending {
      uint64_t id;
      std::string error;
      std::future<Answer> future;
    };
    std::mutex mu;
    std::condition_variable cv;
    std::deque<Pending> pending;
    int64_t unanswered = 0;
    bool reading = true;
    auto cancel = std::make_shared<std::atomic<bool>>(false);  // the client has gone: drop its work
    const int64_t max_inflight = s_.opt_.cfg.max_inflight_per_stream;
    std::thread writer([&] {
      bool broken = false;
      for (;;) {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return !pending.empty() || !reading; });
        if (pending.empty()) return;
        Pending p = std::move(pending.front());
        pending.pop_front();
        lock.unlock();
        v1::ActResponse r;
        r.set_request_id(p.id);
        if (!p.error.empty()) {
          r.set_error(p.error);
        } else {
          const auto a = p.future.get();  // always answered, even if the client has gone
          if (!a.error.empty()) r.set_error(a.error);
          else fill(a, p.id, r);
        }
        if (!broken && (ctx->IsCancelled() || !stream->Write(r))) broken = true, cancel->store(true);
        lock.lock();
        --unanswered;
        lock.unlock();
        cv.notify_all();
      }
    });
    v1::ActRequest req;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return unanswered < max_inflight || cancel->load(); });
        if (cancel->load()) break;
      }
      if (!stream->Read(&req)) break;
      auto f = submit(req, ctx->peer(), cancel);
      std::lock_guard<std::mutex> lock(mu);
      pending.push_back({req.request_id(), f.error, std::move(f.future)});
      ++unanswered;
      cv.notify_all();
    }
    {
      std::lock_guard<std::mutex> lock(mu);
      reading = false;
    }
    cv.notify_all();
    writer.join();
    return grpc::Status::OK;
  }

  grpc::Status SendEpisode(grpc::ServerContext* ctx, const v1::Episode* ep, v1::EpisodeAck* ack) override {
    if (auto st = auth(ctx); !st.ok()) return st;
    if (!s_.store_) return {grpc::StatusCode::FAILED_PRECONDITION, "this server has no episode store (serve.episodes)"};
    const auto p = s_.holder_.get();
    if (!p) return {grpc::StatusCode::UNAVAILABLE, "no policy is being served yet"};
    TransitionData d;
    const auto err = decode_episode(*ep, p->spec(), d);
    if (!err.empty()) return {grpc::StatusCode::INVALID_ARGUMENT, err};
    if (!ep->demo() && ep->policy_version() > p->version())
      return {grpc::StatusCode::INVALID_ARGUMENT, "policy_version: " + std::to_string(ep->policy_version()) +
                                                      " was never served (the current version is " +
                                                      std::to_string(p->version()) + ")"};
    d.attributes = {{"policy_version", std::to_string(ep->policy_version())},
                    {"served_version", std::to_string(p->version())},
                    {"demo", ep->demo() ? "1" : "0"},
                    {"client", ep->client().substr(0, 200)}};
    try {
      const int64_t id = s_.store_->append(d);
      ack->set_episode_id(uint64_t(id));
      ack->set_stored_episodes(uint64_t(id + 1));
      ack->set_served_version(p->version());
    } catch (const StoreFull& e) {  // a real capacity limit: resend later
      spdlog::error("serve: {}", e.what());
      return {grpc::StatusCode::RESOURCE_EXHAUSTED, e.what()};
    } catch (const std::exception& e) {  // anything else is the server's fault, not a busy disk
      spdlog::error("serve: {}", e.what());
      return {grpc::StatusCode::INTERNAL, e.what()};
    }
    spdlog::info("serve: episode {} stored ({} steps, {}policy version {}, success {})", ack->episode_id(), d.n,
                 ep->demo() ? "demo, " : "", ep->policy_version(),
                 std::any_of(d.terminals.begin(), d.terminals.end(), [](uint8_t t) { return t != 0; }));
    return grpc::Status::OK;
  }

 private:
  struct Submitted {
    std::string error;
    std::future<Answer> future;
    explicit operator bool() const { return error.empty(); }
  };

  static grpc::StatusCode status_of(Answer::Failure f) {
    switch (f) {
      case Answer::Failure::unavailable: return grpc::StatusCode::UNAVAILABLE;
      case Answer::Failure::cancelled: return grpc::StatusCode::CANCELLED;
      default: return grpc::StatusCode::INTERNAL;
    }
  }

  Submitted submit(const v1::ActRequest& req, const std::string& peer, CancelFlag cancel) {
    const auto p = s_.holder_.get();
    if (!p) return {"no policy is being served yet", {}};
    auto err = check_act_request(req, p->spec());
    if (!err.empty()) return {err, {}};
    std::optional<uint64_t> seed;
    if (req.has_seed()) seed = req.seed();
    std::string frames;
    for (const auto& im : req.images()) frames += im.data();  // checked: one per camera, in order, sized
    return {"", s_.batcher_->submit(std::vector<float>(req.state().begin(), req.state().end()), seed, std::move(frames),
                                    req.instruction(), peer, std::move(cancel))};
  }

  static void fill(const Answer& a, uint64_t id, v1::ActResponse& r) {
    r.mutable_actions()->Add(a.actions.begin(), a.actions.end());
    r.set_policy_version(a.version);
    r.set_inference_ms(a.inference_ms);
    r.set_queue_ms(a.queue_ms);
    r.set_batch_size(uint32_t(a.batch_size));
    r.set_request_id(id);
    r.set_horizon(uint32_t(a.horizon));
    r.set_action_dim(uint32_t(a.action_dim));
  }

  grpc::Status auth(grpc::ServerContext* ctx) const {
    if (s_.opt_.token.empty()) return grpc::Status::OK;
    const auto& md = ctx->client_metadata();
    const auto it = md.find("authorization");
    if (it == md.end()) return {grpc::StatusCode::UNAUTHENTICATED, "missing metadata 'authorization: Bearer <token>'"};
    if (!same_secret("Bearer " + s_.opt_.token, it->second))
      return {grpc::StatusCode::UNAUTHENTICATED, "wrong token"};
    return grpc::Status::OK;
  }

  PolicyServer& s_;
};

// ---- PolicyServer ----------------------------------------------------------------------------

PolicyServer::PolicyServer(ServerOptions opt, std::shared_ptr<const ServedPolicy> initial) : opt_(std::move(opt)) {
  const auto& c = opt_.cfg;
  if (c.tls_cert.empty() != c.tls_key.empty())
    throw std::invalid_argument("serve.tls_cert / serve.tls_key: give both or neither");
  if (initial) opt_.state_dim = initial->spec().state_dim, opt_.action_dim = initial->spec().action_dim;
  holder_.set(std::move(initial));
  if (!opt_.episodes_dir.empty()) store_ = std::make_unique<EpisodeStore>(opt_.episodes_dir, opt_.state_dim, opt_.action_dim);
  batcher_ = std::make_unique<Batcher>(holder_, c, opt_.seed);
  service_ = std::make_unique<Service>(*this);
  std::shared_ptr<grpc::ServerCredentials> creds;
  if (!c.tls_cert.empty()) {
    grpc::SslServerCredentialsOptions ssl;
    require_regular_file(c.tls_cert, "serve.tls_cert");
    require_regular_file(c.tls_key, "serve.tls_key");
    ssl.pem_key_cert_pairs.push_back({read_file(c.tls_key), read_file(c.tls_cert)});
    creds = grpc::SslServerCredentials(ssl);
  } else {
    creds = grpc::InsecureServerCredentials();
  }
  if (!c.insecure && opt_.token.empty() && c.tls_cert.empty() && !loopback_address(c.listen))
    throw std::invalid_argument("serve.listen: " + c.listen + " is reachable beyond this machine, and there is neither a "
                                "token (--token / --token-file) nor TLS (--tls-cert / --tls-key): anyone who can reach "
                                "it could act and send episodes; add one, or allow it with --insecure (serve.insecure: true)");
  grpc::ServerBuilder b;
  b.AddListeningPort(c.listen, creds, &port_);
  // gRPC's synchronous server takes a thread per call: capped (two per stream, the unary calls
  // and the batcher besides), so that floods of connections cannot grow threads without end.
  grpc::ResourceQuota quota("otql-serve");
  quota.SetMaxThreads(int(2 * c.max_streams + 64));
  b.SetResourceQuota(quota);
  const int limit = int(c.max_message_mb << 20);
  b.SetMaxReceiveMessageSize(limit);
  b.SetMaxSendMessageSize(limit);
  b.RegisterService(service_.get());
  server_ = b.BuildAndStart();
  if (!server_ || port_ == 0)
    throw std::invalid_argument("serve.listen: cannot listen on '" + c.listen + "' (host:port; in use, or not an address here)");
  spdlog::info("serve: listening on {} (port {}){}{}, batch window {} ms, max batch {}, messages up to {} MiB", c.listen,
               port_, opt_.token.empty() ? "" : ", token required", c.tls_cert.empty() ? "" : ", TLS", c.batch_window_ms,
               c.max_batch, c.max_message_mb);
}

PolicyServer::~PolicyServer() { shutdown(1); }

void PolicyServer::swap(std::shared_ptr<const ServedPolicy> p) {
  const auto old = holder_.get();
  const auto same_cameras = [](const PolicySpec& a, const PolicySpec& b) {
    if (a.cameras.size() != b.cameras.size()) return false;
    for (size_t k = 0; k < a.cameras.size(); ++k)
      if (a.cameras[k].height != b.cameras[k].height || a.cameras[k].width != b.cameras[k].width) return false;
    return a.instruction == b.instruction;
  };
  if (old && p && (old->spec().state_dim != p->spec().state_dim || old->spec().action_dim != p->spec().action_dim ||
                   old->spec().horizon != p->spec().horizon || !same_cameras(old->spec(), p->spec())))
    throw std::invalid_argument("hot swap: the new policy's widths or cameras differ from the served one's");
  const auto v = p ? p->version() : 0;
  holder_.set(std::move(p));
  spdlog::info("serve: now serving policy version {}", v);
}

void PolicyServer::shutdown(double grace_s) {
  if (down_.exchange(true)) return;
  if (server_) server_->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(int64_t(grace_s * 1000)));
  if (batcher_) batcher_->stop();
  if (server_) server_->Wait();
  const auto s = batcher_ ? batcher_->stats() : Batcher::Stats{};
  spdlog::info("serve: stopped after {} requests in {} batches (largest {})", s.requests, s.batches, s.max_batch);
}

// ---- rounds.source: external -------------------------------------------------------------------

void ServerEpisodeSource::publish(Agent& agent, const TrainConfig& cfg, uint64_t version) {
  const std::string source = cfg.task + " policy version " + std::to_string(version);
  if (cfg.serve.backend == "torchscript") {
    const auto bytes = export_agent_bytes(agent, cfg, "version " + std::to_string(version));
    server_.swap(std::make_shared<const ServedPolicy>(bytes, version, source));
    return;
  }
  server_.swap(std::make_shared<const ServedPolicy>(copy_run_agent(cfg, agent), cfg, version, source));
}

ExternalEpisode ServerEpisodeSource::wait_episode(int64_t index) {
  auto* store = server_.store();
  if (!store) throw std::logic_error("rounds.source: external: the server has no episode store");
  auto last = Clock::now();
  while (!store->wait_for(index + 1, std::chrono::milliseconds(1000)))
    if (ms_between(last, Clock::now()) > 60000) {
      spdlog::info("rounds: waiting for episode {} ({} stored so far)", index, store->size());
      last = Clock::now();
    }
  ExternalEpisode e;
  std::string version;
  e.data = store->read(index, &version, &e.demo);
  e.policy_version = std::stoull(version);
  return e;
}

std::string read_token_file(const std::string& path) {
  if (path.empty()) return "";
  require_regular_file(path, "token file");
  std::string t = read_file(path);
  while (!t.empty() && (t.back() == '\n' || t.back() == '\r' || t.back() == ' ')) t.pop_back();
  if (t.empty() || t.find('\n') != std::string::npos)
    throw std::invalid_argument("token file: " + path + ": one non-empty line expected");
  return t;
}

}  // namespace otql::serve
