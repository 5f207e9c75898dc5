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

// Checkpoint files carry their own checksum: the archive's bytes, then a 24-byte trailer
// "OTQLCKPT" ⊕ the archive's size (uint64, little-endian) ⊕ its CRC-32 (uint32) ⊕ version 1
// (uint32), so that a copied .pt verifies without its .crc32 side file.
std::string seal_checkpoint(const std::string& archive);
// The archive inside a checkpoint file, verified: a sealed file by its trailer, an older one by
// its .crc32 side file when there is one (else loaded unverified, with `*unverified` set).
// Throws std::invalid_argument("<path>: damaged checkpoint: …") on any mismatch, before any
// parser reads the bytes.
std::string unseal_checkpoint(const std::string& path, bool* unverified = nullptr);

}  // namespace otql
