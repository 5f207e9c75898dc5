#include "otql/core/files.h"

#include "otql/core/errors.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>
#include <array>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace otql {

namespace {
const std::array<uint32_t, 256>& crc32_table() {
  static const auto table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  return table;
}
}  // namespace

void write_file_atomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw IoError(path + ": cannot write: " + std::strerror(errno));
  // Any failure (ENOSPC may also surface only at fsync or close) removes the temporary file,
  // and the file under `path` stays what it was.
  const auto fail = [&](const char* what, int err) {
    ::unlink(tmp.c_str());
    throw IoError(path + ": " + what + " failed: " + std::strerror(err) + " (nothing was replaced)");
  };
  size_t done = 0;
  while (done < content.size()) {
    const ssize_t w = ::write(fd, content.data() + done, content.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      fail("write", err);
    }
    done += static_cast<size_t>(w);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    fail("fsync", err);
  }
  if (::close(fd) != 0) fail("close", errno);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) fail("rename", errno);
}

uint32_t crc32_of_bytes(const std::string& bytes) {
  uint32_t crc = 0xFFFFFFFFu;
  for (unsigned char c : bytes) crc = crc32_table()[(crc ^ c) & 0xFF] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

namespace {
constexpr char kSealMagic[8] = {'O', 'T', 'Q', 'L', 'C', 'K', 'P', 'T'};
constexpr size_t kSealSize = 24;

void put_le(std::string& out, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(char((v >> (8 * i)) & 0xFF));
}
uint64_t get_le(const std::string& in, size_t at, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= uint64_t(static_cast<unsigned char>(in[at + size_t(i)])) << (8 * i);
  return v;
}
}  // namespace

std::string seal_checkpoint(const std::string& archive) {
  std::string out = archive;
  out.append(kSealMagic, sizeof kSealMagic);
  put_le(out, archive.size(), 8);
  put_le(out, crc32_of_bytes(archive), 4);
  put_le(out, 1, 4);
  return out;
}

std::string unseal_checkpoint(const std::string& path, bool* unverified) {
  if (unverified) *unverified = false;
  std::string bytes = read_file(path);
  const size_t n = bytes.size();
  if (n >= kSealSize && std::memcmp(bytes.data() + n - kSealSize, kSealMagic, sizeof kSealMagic) == 0) {
    const uint64_t size = get_le(bytes, n - 16, 8);
    const auto crc = uint32_t(get_le(bytes, n - 8, 4));
    const auto version = uint32_t(get_le(bytes, n - 4, 4));
    if (version != 1)
      throw std::invalid_argument(path + ": checkpoint format version " + std::to_string(version) +
                                  " (this otql reads version 1; a newer otql wrote it?)");
    if (size != n - kSealSize)
      throw std::invalid_argument(path + ": damaged checkpoint: " + std::to_string(n - kSealSize) +
                                  " bytes before its trailer, which says " + std::to_string(size) + " (truncated or altered)");
    bytes.resize(size_t(size));
    const uint32_t have = crc32_of_bytes(bytes);
    if (have != crc)
      throw std::invalid_argument(path + ": damaged checkpoint: CRC-32 " + std::to_string(have) + ", its trailer says " +
                                  std::to_string(crc) + " (altered)");
    return bytes;
  }
  // An older checkpoint: its .crc32 side file, if any.
  const std::string side = path + ".crc32";
  if (!std::filesystem::exists(side)) {
    // Not sealed and no side file: an older checkpoint copied without its .crc32 (the caller warns).
    if (unverified) *unverified = true;
    return bytes;
  }
  unsigned expected = 0;
  long long expected_size = -1;
  if (std::sscanf(read_file(side).c_str(), "%8x %lld", &expected, &expected_size) != 2)
    throw std::invalid_argument(side + ": not a checksum file (expected '<crc32 hex> <size>')");
  const uint32_t crc = crc32_of_bytes(bytes);
  if (static_cast<long long>(n) != expected_size || crc != expected)
    throw std::invalid_argument(path + ": damaged checkpoint: " + std::to_string(n) + " bytes with CRC-32 " +
                                std::to_string(crc) + ", its .crc32 says " + std::to_string(expected_size) +
                                " bytes with " + std::to_string(expected) + " (truncated or altered)");
  return bytes;
}

void require_regular_file(const std::string& path, const std::string& what) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) throw std::invalid_argument(what + ": " + path + ": file not found");
  if (!std::filesystem::is_regular_file(st))
    throw std::invalid_argument(what + ": " + path + ": not a regular file (a FIFO, device or directory is refused)");
}

uint32_t crc32_of_file(const std::string& path, int64_t& size) {
  const auto& table = crc32_table();
  require_regular_file(path, "checksum");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  uint32_t crc = 0xFFFFFFFFu;
  size = 0;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), std::streamsize(buf.size()));
    const std::streamsize n = in.gcount();
    for (std::streamsize i = 0; i < n; ++i) crc = table[(crc ^ uint8_t(buf[size_t(i)])) & 0xFF] ^ (crc >> 8);
    size += n;
  }
  return crc ^ 0xFFFFFFFFu;
}

std::string read_file(const std::string& path) {
  require_regular_file(path, "read");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace otql
