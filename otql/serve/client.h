// A small C++ client of proto/otql_policy.proto (otql sim-client, otql bench serve, the tests).
// The Python one is clients/python/otql_client.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "otql_policy.grpc.pb.h"

namespace otql::serve {

class Client {
 public:
  // `own_connection`: a TCP connection of its own (not shared with other clients of this
  // process), as separate robots would have. `tls_ca`: a PEM file to verify the server with
  // (empty: plain text).
  explicit Client(const std::string& addr, std::string token = "", bool own_connection = false,
                  const std::string& tls_ca = "", double timeout_s = 30);
  // Waits up to `timeout_s` for the connection. On failure: UNAVAILABLE with a message that
  // tells a TLS / plaintext mismatch (something accepts TCP there, but the handshake fails)
  // from nothing listening.
  grpc::Status connect(double timeout_s);
  grpc::Status spec(v1::Spec& out);
  grpc::Status act(const std::vector<float>& state, std::optional<uint64_t> seed, v1::ActResponse& out);
  grpc::Status act(const v1::ActRequest& req, v1::ActResponse& out);
  grpc::Status send_episode(const v1::Episode& e, v1::EpisodeAck& ack);
  // A context with the token and the deadline set (for StreamAct and the like).
  std::unique_ptr<grpc::ClientContext> context() const;
  v1::Policy::Stub& stub() { return *stub_; }

 private:
  std::string addr_, token_;
  bool tls_ = false;
  double timeout_s_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Policy::Stub> stub_;
};

}  // namespace otql::serve
