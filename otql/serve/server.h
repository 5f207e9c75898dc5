// `otql serve`: the gRPC service of proto/otql_policy.proto around a ServedPolicy.
//   - Act / StreamAct requests are checked (decode.h), then queued; one batcher thread runs
//     everything that arrived within serve.batch_window_ms of the first queued request (at most
//     serve.max_batch) through the policy as one batch, with the policy it took at the batch's
//     start (a hot swap never splits a batch, nor a chunk).
//   - SendEpisode stores through EpisodeStore (acknowledged once durable).
//   - A shared token (metadata "authorization: Bearer <token>") is checked on every call; TLS
//     from PEM files; explicit message size limits; 127.0.0.1 unless told otherwise, and an
//     address beyond loopback with neither token nor TLS only with serve.insecure.
//   - Bounds: serve.max_streams open streams, serve.max_inflight_per_stream unanswered requests
//     per stream (then the stream is not read: backpressure), work of a cancelled call dropped,
//     gRPC's threads capped, the request log rotated.
// Every request's queue and inference time and its batch's size go to the log (a summary line
// every serve.log_every requests) and, with serve.request_log, to a CSV.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "otql/runner/serve_config.h"
#include "otql/runner/train.h"
#include "otql/serve/episode_store.h"
#include "otql/serve/policy.h"

namespace grpc {
class Server;
}

namespace otql::serve {

struct Answer {
  std::vector<float> actions;  // horizon · action_dim
  uint64_t version = 0;
  double inference_ms = 0, queue_ms = 0;
  int64_t batch_size = 0, horizon = 0, action_dim = 0;
  std::string error;  // non-empty: no chunk (the status below says why)
  // With `error`: unavailable — no policy yet, or shutting down (a client may retry);
  // internal — the policy itself failed (PolicyFailure or any exception: do not retry);
  // cancelled — the caller went away before its turn (the work was dropped).
  enum class Failure { none, unavailable, internal, cancelled } failure = Failure::none;
};

// Set by a caller that has gone away: its queued requests are dropped, not run.
using CancelFlag = std::shared_ptr<std::atomic<bool>>;

// The queue and the one thread that runs batches.
class Batcher {
 public:
  Batcher(PolicyHolder& holder, const ServeConfig& cfg, uint64_t seed);
  ~Batcher();
  // `frames`: the request's images, camera after camera (empty for a state-only policy);
  // `instruction`: "" for the policy's own; `peer`: who asks (the adaptive window counts the
  // active peers); `cancel`: set when the caller has gone (the job is then dropped).
  std::future<Answer> submit(std::vector<float> state, std::optional<uint64_t> seed, std::string frames = {},
                             std::string instruction = {}, const std::string& peer = "", CancelFlag cancel = nullptr);
  void stop();  // answers what is queued, then ends the thread

  struct Stats {
    int64_t requests = 0, batches = 0, max_batch = 0, dropped = 0;  // dropped: cancelled before their batch
  };
  Stats stats() const;

 private:
  struct Job {
    std::vector<float> state;
    std::optional<uint64_t> seed;
    std::string frames;
    torch::Tensor words;  // the instruction's word ids [1, W], tokenized on the caller's thread (undefined: none)
    std::chrono::steady_clock::time_point arrived;
    std::promise<Answer> done;
    CancelFlag cancel;
  };
  void loop();
  void run(std::vector<Job>& jobs);
  void log_summary();
  int64_t active_peers(std::chrono::steady_clock::time_point now);  // with mu_ held
  void log_request(const std::string& line);

  PolicyHolder& holder_;
  ServeConfig cfg_;
  at::Generator gen_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Job> q_;
  bool stop_ = false;
  Stats stats_;
  std::vector<double> window_latency_, window_batch_;
  std::ofstream request_log_;
  int64_t request_log_bytes_ = 0;
  std::map<std::string, std::chrono::steady_clock::time_point> peers_;  // last request per peer (bounded)
  std::chrono::steady_clock::time_point t0_;
  std::thread thread_;
};

struct ServerOptions {
  ServeConfig cfg;
  std::string token;         // empty: no token
  std::string episodes_dir;  // empty: SendEpisode is refused (FAILED_PRECONDITION)
  uint64_t seed = 0;         // the noise stream of requests without a seed
  int64_t state_dim = 0, action_dim = 0;  // the episode store's widths (default: the initial policy's)
  bool rounds = false;       // a trainer is behind this server (GetSpec.rounds)
};

class PolicyServer {
 public:
  // Listens at once (std::invalid_argument naming serve.listen when it cannot). `initial` may be
  // null (rounds: the trainer publishes the first policy): Act is UNAVAILABLE until then.
  PolicyServer(ServerOptions opt, std::shared_ptr<const ServedPolicy> initial);
  ~PolicyServer();
  int port() const { return port_; }
  void swap(std::shared_ptr<const ServedPolicy> p);
  std::shared_ptr<const ServedPolicy> policy() const { return holder_.get(); }
  EpisodeStore* store() { return store_.get(); }
  // Stops taking calls, answers those in flight (at most `grace_s`), stops the batcher.
  void shutdown(double grace_s = 5);
  Batcher::Stats stats() const { return batcher_->stats(); }

  class Service;

 private:
  ServerOptions opt_;
  PolicyHolder holder_;
  std::unique_ptr<EpisodeStore> store_;
  std::unique_ptr<Batcher> batcher_;
  std::unique_ptr<Service> service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  std::atomic<bool> down_{false};
  std::atomic<int64_t> streams_{0};  // open StreamAct calls
};

// rounds.source: external through a PolicyServer: publish() copies the agent (copy_run_agent;
// serve.backend torchscript: exports it, self-checked) and swaps the copy in; wait_episode()
// reads the server's store.
class ServerEpisodeSource : public EpisodeSource {
 public:
  explicit ServerEpisodeSource(PolicyServer& server) : server_(server) {}
  void publish(Agent& agent, const TrainConfig& cfg, uint64_t version) override;
  ExternalEpisode wait_episode(int64_t index) override;

 private:
  PolicyServer& server_;
};

// The token of --token / --token-file / serve.token_file ("" if none); a token file must hold
// one non-empty line (std::invalid_argument naming it otherwise).
std::string read_token_file(const std::string& path);

}  // namespace otql::serve
