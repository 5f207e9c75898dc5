// The settings of the gRPC policy server (otql/serve/): `otql serve` and `otql train` with
// runner.mode: rounds, rounds.source: external. A plain struct here (runner layer) so that
// TrainConfig can hold it; the server itself lives in otql/serve/ (docs/design.md).
#pragma once

#include <cstdint>
#include <string>

#include "otql/core/config.h"
#include "otql/core/runtime.h"

namespace otql {

struct ServeConfig {
  std::string listen = "127.0.0.1:50051";  // host:port; 127.0.0.1 unless set (port 0: any free port)
  std::string token_file;                  // a file holding the shared token; empty: no token
  std::string tls_cert, tls_key;           // PEM files; both or neither
  double batch_window_ms = 2.0;            // requests arriving within it run as one batch
  int64_t max_batch = 64;                  // requests per batch at most
  int64_t max_message_mb = 16;             // gRPC receive/send limit per message
  int64_t log_every = 1000;                // requests between latency / batch-size log lines
  std::string request_log;                 // CSV of every request (latency, batch size); empty: none
  std::string episodes;                    // episode store folder; empty: <run>/episodes (serve --run)
  std::string backend = "auto";            // agent | torchscript | auto (agent for runs; see otql/serve/policy.h)
  // The batch window applies only while more than one client is active (a request in the last
  // adaptive_idle_ms from another peer); a single robot's request runs at once. false: always wait.
  bool adaptive_window = true;
  double adaptive_idle_ms = 100;
  int64_t max_streams = 64;              // open StreamAct calls at most (more: RESOURCE_EXHAUSTED)
  int64_t max_inflight_per_stream = 8;   // a stream's requests queued or unanswered at most: the server
                                         // stops reading it beyond that (backpressure on a client that
                                         // does not read its answers)
  int64_t request_log_max_mb = 64;       // request_log is rotated to <file>.1 beyond this size
  bool insecure = false;                 // listening beyond loopback with neither token nor TLS: refused unless true

  template <class V>
  void visit(V& v) {
    v("listen", listen);
    v("token_file", token_file, file_path());
    v("tls_cert", tls_cert, file_path());
    v("tls_key", tls_key, file_path());
    v("batch_window_ms", batch_window_ms, in_range(0, 1000));
    v("max_batch", max_batch, at_least(1));
    v("max_message_mb", max_message_mb, in_range(1, 1024));
    v("log_every", log_every, at_least(1));
    v("request_log", request_log, file_path());
    v("episodes", episodes, file_path());
    v("backend", backend, one_of({"auto", "agent", "torchscript"}));
    v("adaptive_window", adaptive_window);
    v("adaptive_idle_ms", adaptive_idle_ms, in_range(0, 60000));
    v("max_streams", max_streams, in_range(1, 4096));
    v("max_inflight_per_stream", max_inflight_per_stream, in_range(1, 4096));
    v("request_log_max_mb", request_log_max_mb, in_range(1, 1 << 20));
    v("insecure", insecure);
  }
};

// `otql serve --config FILE`: the runtime keys and the serve section.
struct ServeCommandConfig {
  RuntimeConfig runtime;
  ServeConfig serve;
  template <class V>
  void visit(V& v) {
    runtime.visit(v);
    v.section("serve", serve);
  }
};

}  // namespace otql
