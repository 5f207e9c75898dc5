#include "otql/serve/client.h"

#include "otql/core/files.h"

namespace otql::serve {

Client::Client(const std::string& addr, std::string token, bool own_connection, const std::string& tls_ca, double timeout_s)
    : token_(std::move(token)), timeout_s_(timeout_s) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  if (own_connection) args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  std::shared_ptr<grpc::ChannelCredentials> creds;
  if (!tls_ca.empty()) {
    grpc::SslCredentialsOptions o;
    o.pem_root_certs = read_file(tls_ca);
    creds = grpc::SslCredentials(o);
  } else {
    creds = grpc::InsecureChannelCredentials();
  }
  stub_ = v1::Policy::NewStub(grpc::CreateCustomChannel(addr, creds, args));
}

std::unique_ptr<grpc::ClientContext> Client::context() const {
  auto c = std::make_unique<grpc::ClientContext>();
  if (!token_.empty()) c->AddMetadata("authorization", "Bearer " + token_);
  c->set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(int64_t(timeout_s_ * 1000)));
  c->set_wait_for_ready(true);  // a server that is (re)starting is waited for, up to the deadline
  return c;
}

grpc::Status Client::spec(v1::Spec& out) {
  auto c = context();
  return stub_->GetSpec(c.get(), v1::SpecRequest{}, &out);
}

grpc::Status Client::act(const std::vector<float>& state, std::optional<uint64_t> seed, v1::ActResponse& out) {
  v1::ActRequest r;
  r.mutable_state()->Add(state.begin(), state.end());
  if (seed) r.set_seed(*seed);
  return act(r, out);
}

grpc::Status Client::act(const v1::ActRequest& req, v1::ActResponse& out) {
  auto c = context();
  return stub_->Act(c.get(), req, &out);
}

grpc::Status Client::send_episode(const v1::Episode& e, v1::EpisodeAck& ack) {
  auto c = context();
  return stub_->SendEpisode(c.get(), e, &ack);
}

}  // namespace otql::serve
