#include "otql/runner/tensorboard.h"

#include <unistd.h>

#include <array>
#include <chrono>
#include <filesystem>

#include "otql/core/errors.h"
#include "tensorboard_event.pb.h"

namespace otql {

namespace {
std::array<uint32_t, 256> crc32c_table() {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;  // reflected Castagnoli
    t[i] = c;
  }
  return t;
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}
}  // namespace

uint32_t crc32c(const void* data, size_t n) {
  static const auto table = crc32c_table();
  const auto* p = static_cast<const uint8_t*>(data);
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) c = table[(c ^ p[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

uint32_t masked_crc32c(const void* data, size_t n) {
  const uint32_t c = crc32c(data, n);
  return ((c >> 15) | (c << 17)) + 0xa282ead8u;
}

EventWriter::EventWriter(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  char host[256] = "host";
  gethostname(host, sizeof host - 1);
  path_ = dir + "/events.out.tfevents." + std::to_string(int64_t(now_s())) + "." + host + "." +
          std::to_string(int64_t(getpid())) + ".otql";
  f_ = std::fopen(path_.c_str(), "ab");
  if (!f_) throw IoError(path_ + ": cannot open the TensorBoard event file (runner.tensorboard=false turns it off)");
  tb::Event e;
  e.set_wall_time(now_s());
  e.set_file_version("brain.Event:2");
  record(e.SerializeAsString());
}

EventWriter::~EventWriter() {
  if (f_) std::fclose(f_);
}

void EventWriter::scalars(int64_t step, const std::vector<std::pair<std::string, double>>& values) {
  tb::Event e;
  e.set_wall_time(now_s());
  e.set_step(step);
  auto* s = e.mutable_summary();
  for (const auto& [tag, v] : values) {
    auto* val = s->add_value();
    val->set_tag(tag);
    val->set_simple_value(float(v));
  }
  record(e.SerializeAsString());
}

void EventWriter::record(const std::string& bytes) {
  uint8_t len[8];
  const uint64_t n = bytes.size();
  for (int i = 0; i < 8; ++i) len[i] = uint8_t(n >> (8 * i));
  const uint32_t len_crc = masked_crc32c(len, 8), data_crc = masked_crc32c(bytes.data(), bytes.size());
  uint8_t c1[4], c2[4];
  for (int i = 0; i < 4; ++i) c1[i] = uint8_t(len_crc >> (8 * i)), c2[i] = uint8_t(data_crc >> (8 * i));
  const bool ok = std::fwrite(len, 1, 8, f_) == 8 && std::fwrite(c1, 1, 4, f_) == 4 &&
                  std::fwrite(bytes.data(), 1, bytes.size(), f_) == bytes.size() && std::fwrite(c2, 1, 4, f_) == 4 &&
                  std::fflush(f_) == 0;
  if (!ok) throw IoError(path_ + ": a TensorBoard event could not be written (disk full?)");
}

}  // namespace otql
