// libFuzzer target (clang-14 -fsanitize=fuzzer,address,undefined; tests/fuzz/serve_decode.sh):
// every byte string that protobuf parses as an ActRequest or an Episode goes through the
// server's request checks (otql/serve/decode.h) against a state-only spec and a spec with a
// camera. They must return a message or "", never crash, read out of bounds or allocate
// without bound (libFuzzer's -rss_limit_mb and -malloc_limit_mb catch the last).
#include <cstddef>
#include <cstdint>
#include <string>

#include "otql/serve/decode.h"

namespace {

otql::serve::PolicySpec spec(bool camera) {
  otql::serve::PolicySpec s;
  s.state_dim = 4, s.action_dim = 2, s.horizon = 3, s.task = "fuzz", s.agent = "fuzz";
  s.action_low = {-1.f, -1.f}, s.action_high = {1.f, 1.f};  // the bounds check runs too
  if (camera) s.cameras = {{"front", 2, 2, 3}}, s.instruction = true;
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const otql::serve::PolicySpec specs[2] = {spec(false), spec(true)};
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  otql::serve::v1::ActRequest r;
  if (r.ParseFromString(bytes))
    for (const auto& s : specs) (void)otql::serve::check_act_request(r, s);
  otql::serve::v1::Episode e;
  if (e.ParseFromString(bytes))
    for (const auto& s : specs) {
      otql::TransitionData d;
      (void)otql::serve::decode_episode(e, s, d);
    }
  return 0;
}
