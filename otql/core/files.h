// File helpers: every result file is written atomically (temp file + fsync + rename), so a
// killed run never leaves a half-written config, summary or checkpoint behind.
#pragma once

#include <cstdint>
#include <string>

namespace otql {

void write_file_atomic(const std::string& path, const std::string& content);
std::string read_file(const std::string& path);  // throws std::runtime_error naming the file
// Throws std::invalid_argument("<what>: <path>: ...") unless `path` is an existing regular file:
// opening a FIFO or a device blocks or never ends, so such paths are refused before any open().
void require_regular_file(const std::string& path, const std::string& what);
// CRC-32 (IEEE 802.3, as zlib) of a file's bytes, and its size; throws naming the file.
uint32_t crc32_of_file(const std::string& path, int64_t& size);
uint32_t crc32_of_bytes(const std::string& bytes);  // the same CRC-32 (zlib's) of a buffer

}  // namespace otql
