// Minimal RAII HDF5 access (C API) for float/double/int datasets and string attributes.
// Every failure names the file and the dataset key. Writes go to a temp file renamed at close.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace otql {

struct H5Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class H5Writer {
 public:
  explicit H5Writer(const std::string& path);  // writes path.tmp.<pid>, renamed by close()
  ~H5Writer();
  void write(const std::string& key, const std::vector<float>& data, const std::vector<int64_t>& dims);
  void write(const std::string& key, const std::vector<double>& data, const std::vector<int64_t>& dims);
  void write(const std::string& key, const std::vector<uint8_t>& data, const std::vector<int64_t>& dims);
  // Frames [N, H, W, C] as uint8, chunked by 64 frames, deflate-compressed and Fletcher-32
  // checksummed (a flipped byte fails the read instead of loading a damaged image).
  void write_images(const std::string& key, const std::vector<uint8_t>& data, const std::vector<int64_t>& dims);
  void attr(const std::string& name, const std::string& value);
  void attr(const std::string& name, int64_t value);
  void close();  // flush and atomically rename into place

 private:
  void write_raw(const std::string& key, const void* data, int64_t type, const std::vector<int64_t>& dims,
                 bool images = false);
  std::string path_, tmp_;
  int64_t file_ = -1;
};

class H5Reader {
 public:
  explicit H5Reader(const std::string& path);  // throws H5Error: missing, not HDF5, unreadable
  ~H5Reader();
  bool has(const std::string& key) const;
  std::vector<int64_t> dims(const std::string& key) const;
  std::vector<float> read_float(const std::string& key) const;  // converts from any numeric type
  std::vector<uint8_t> read_bool(const std::string& key) const;
  // A dataset stored as unsigned 8-bit integers, read as is (no conversion from other types:
  // anything else is refused naming the key); a checksum failure is a read error naming it.
  std::vector<uint8_t> read_u8(const std::string& key) const;
  std::string attr_string(const std::string& name, const std::string& fallback = "") const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int64_t file_ = -1;
};

}  // namespace otql
