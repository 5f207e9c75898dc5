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
