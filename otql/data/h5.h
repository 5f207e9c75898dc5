// Minimal RAII HDF5 access (C API) for float/double/int/bool datasets and string attributes.
// Every failure names the file and the dataset key. Writes go to a temp file renamed at close.
// Every dataset we write is chunked with a Fletcher-32 checksum, so a flipped byte in its data
// fails the read (naming the key) instead of loading silently.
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
  // `in_memory`: the file is built in memory (HDF5's core driver, no backing store) and nothing
  // touches the disk; close() leaves its bytes in image(). HDF5 1.10 cannot recover from a write
  // to disk that fails (a full disk leaves a file it can neither close nor forget, and its
  // library teardown then crashes at exit), so a writer that must survive a full disk and keep
  // running (otql serve's episode store) writes the image itself.
  H5Writer(const std::string& path, bool in_memory);
  const std::string& image() const { return image_; }
  ~H5Writer();
  void write(const std::string& key, const std::vector<float>& data, const std::vector<int64_t>& dims);
  void write(const std::string& key, const std::vector<double>& data, const std::vector<int64_t>& dims);
  void write(const std::string& key, const std::vector<uint8_t>& data, const std::vector<int64_t>& dims);
  // 0/1 flags as an HDF5 boolean: the enum {FALSE = 0, TRUE = 1} on int8 that h5py writes for
  // numpy bool and reads back as numpy bool.
  void write_bool(const std::string& key, const std::vector<uint8_t>& data, const std::vector<int64_t>& dims);
  // Frames [N, H, W, C] as uint8, chunked by 64 frames, deflate-compressed and Fletcher-32
  // checksummed (a flipped byte fails the read instead of loading a damaged image).
  void write_images(const std::string& key, const std::vector<uint8_t>& data, const std::vector<int64_t>& dims);
  // A fixed-length UTF-8 string (h5py returns bytes: .decode(); h5.cpp says why not variable-length).
  void attr(const std::string& name, const std::string& value);
  void attr(const std::string& name, int64_t value);
  void close();  // flush and atomically rename into place

 private:
  void write_raw(const std::string& key, const void* data, int64_t type, const std::vector<int64_t>& dims,
                 bool images = false);
  std::string path_, tmp_, image_;
  int64_t file_ = -1;
  bool in_memory_ = false;
};

class H5Reader {
 public:
  explicit H5Reader(const std::string& path);  // throws H5Error: missing, not HDF5, unreadable
  ~H5Reader();
  bool has(const std::string& key) const;
  std::vector<int64_t> dims(const std::string& key) const;
  std::vector<float> read_float(const std::string& key) const;  // converts from any numeric type
  // 0/1 flags stored as any integer type or as a 1-byte enum (HDF5/h5py booleans), raw values
  // returned (the caller checks they are 0 or 1).
  std::vector<uint8_t> read_bool(const std::string& key) const;
  // A dataset stored as unsigned 8-bit integers, read as is (no conversion from other types:
  // anything else is refused naming the key); a checksum failure is a read error naming it.
  std::vector<uint8_t> read_u8(const std::string& key) const;
  // Before anything is allocated: the dataset's declared size must fit `max_bytes` (as `elem`-byte
  // values) and, where the file stores it uncompressed, must be what the file actually holds
  // (a forged or truncated header declaring 10^11 rows is refused naming the key).
  void check_size(const std::string& key, int64_t elem, int64_t max_bytes) const;
  bool is_float(const std::string& key) const;    // stored as a floating-point type
  bool is_integer(const std::string& key) const;  // stored as an integer type
  // A fixed- or variable-length string attribute (ASCII or UTF-8); `fallback` when it is absent
  // or not a string.
  std::string attr_string(const std::string& name, const std::string& fallback = "") const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int64_t file_ = -1;
};

}  // namespace otql
