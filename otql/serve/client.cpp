#include "otql/serve/client.h"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>

#include "otql/core/files.h"

namespace otql::serve {

Client::Client(const std::string& addr, std::string token, bool own_connection, const std::string& tls_ca, double timeout_s)
    : addr_(addr), token_(std::move(token)), tls_(!tls_ca.empty()), timeout_s_(timeout_s) {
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
  channel_ = grpc::CreateCustomChannel(addr, creds, args);
  stub_ = v1::Policy::NewStub(channel_);
}

namespace {
// Whether something accepts a TCP connection at host:port (within 2 s).
bool tcp_open(const std::string& addr) {
  const auto colon = addr.rfind(':');
  if (colon == std::string::npos) return false;
  std::string host = addr.substr(0, colon);
  const std::string port = addr.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[') host = host.substr(1, host.size() - 2);
  addrinfo hints{}, *res = nullptr;
  hints.ai_socktype = SOCK_STREAM;
  if (getaddrinfo(host.c_str(), port.c_str(), &hints, &res) != 0) return false;
  bool open = false;
  for (addrinfo* r = res; r && !open; r = r->ai_next) {
    const int fd = socket(r->ai_family, r->ai_socktype | SOCK_NONBLOCK, r->ai_protocol);
    if (fd < 0) continue;
    if (::connect(fd, r->ai_addr, r->ai_addrlen) == 0) {
      open = true;
    } else if (errno == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      int err = 0;
      socklen_t len = sizeof err;
      open = poll(&p, 1, 2000) == 1 && getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) == 0 && err == 0;
    }
    close(fd);
  }
  freeaddrinfo(res);
  return open;
}
}  // namespace

grpc::Status Client::connect(double timeout_s) {
  // Tried in short steps: after 2 s without a connection, a port that takes no TCP connection
  // means nothing listens, one that does means the handshake fails (after 3 s).
  const auto t0 = std::chrono::steady_clock::now();
  bool open = false, probed = false;
  for (;;) {
    if (channel_->WaitForConnected(std::chrono::system_clock::now() + std::chrono::milliseconds(250)))
      return grpc::Status::OK;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (s >= 2 && !probed) open = tcp_open(addr_), probed = true;
    if ((probed && !open) || (s >= 3 && open) || s >= timeout_s) break;
  }
  if (open)
    return {grpc::StatusCode::UNAVAILABLE,
            "a server accepts TCP connections at " + addr_ + " but the connection does not come up: a TLS / plaintext "
            "mismatch? This client speaks " + std::string(tls_ ? "TLS (--tls-ca): is the server plaintext? drop --tls-ca"
                                                               : "plaintext: is the server TLS? give --tls-ca CA.pem") +
                ", or a wrong CA"};
  return {grpc::StatusCode::UNAVAILABLE,
          "nothing listens at " + addr_ + " (no TCP connection within 2 s): is `otql serve` running there?"};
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
