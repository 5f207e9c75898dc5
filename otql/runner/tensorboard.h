// TensorBoard event files beside a run's CSVs (runner.tensorboard, on by default): scalars as
// `Event` protobuf messages (proto/tensorboard_event.proto, TensorFlow's field numbers) in
// TFRecord framing — per record a little-endian uint64 length, the masked CRC32C of those 8
// bytes, the message, the masked CRC32C of the message (mask: rotate right by 15, add 0xa282ead8).
// Each attempt of a run (a start or a resume) opens its own file,
// <run>/tb/events.out.tfevents.<unix seconds>.<host>.<pid>.otql, whose first event names the
// format ("brain.Event:2"); TensorBoard reads them all. Records are flushed as written; a write
// that fails stops the run (IoError), as a CSV row's would.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace otql {

uint32_t crc32c(const void* data, size_t n);  // CRC-32C (Castagnoli), as TFRecord uses
uint32_t masked_crc32c(const void* data, size_t n);

class EventWriter {
 public:
  explicit EventWriter(const std::string& dir);  // creates dir; throws IoError
  ~EventWriter();
  EventWriter(const EventWriter&) = delete;
  EventWriter& operator=(const EventWriter&) = delete;

  // One event at `step` holding one value per (tag, value).
  void scalars(int64_t step, const std::vector<std::pair<std::string, double>>& values);
  const std::string& path() const { return path_; }

 private:
  void record(const std::string& bytes);
  std::string path_;
  std::FILE* f_ = nullptr;
};

}  // namespace otql
