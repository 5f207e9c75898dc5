#include "otql/data/h5.h"

#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>

// Exported by libhdf5 (H5checksum.c) but declared only in its private headers.
extern "C" uint32_t H5_checksum_metadata(const void* data, size_t len, uint32_t initval);

namespace otql {

namespace {
// HDF5 prints its own error stack by default; we report errors ourselves.
void silence_hdf5() {
  static bool done = false;
  if (!done) H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr), done = true;
}
}  // namespace

H5Writer::H5Writer(const std::string& path) : H5Writer(path, false) {}

H5Writer::H5Writer(const std::string& path, bool in_memory)
    : path_(path), tmp_(path + ".tmp." + std::to_string(::getpid())), in_memory_(in_memory) {
  silence_hdf5();
  // The 1.10 file format: superblock v3, object headers v2 and the chunk indexes carry
  // checksums, so damaged metadata (a flipped datatype, layout or chunk-index entry) is refused
  // too, not only damaged chunks (Fletcher-32). h5py (HDF5 >= 1.10) reads these files.
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_libver_bounds(fapl, H5F_LIBVER_V110, H5F_LIBVER_LATEST);
  if (in_memory) H5Pset_fapl_core(fapl, 1 << 20, 0);
  file_ = H5Fcreate(tmp_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  if (file_ < 0) throw H5Error(path + ": cannot create HDF5 file");
}

H5Writer::~H5Writer() {
  if (file_ >= 0) {
    H5Fclose(hid_t(file_));
    if (!in_memory_) std::remove(tmp_.c_str());  // not closed properly: leave nothing half-written behind
  }
}

void H5Writer::write_raw(const std::string& key, const void* data, int64_t type, const std::vector<int64_t>& dims,
                         bool images) {
  std::vector<hsize_t> d(dims.begin(), dims.end());
  hid_t space = H5Screate_simple(int(d.size()), d.data(), nullptr);
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  bool nonempty = !d.empty();
  for (hsize_t x : d) nonempty = nonempty && x > 0;
  if (nonempty) {
    // Chunks of 64 frames (images) or ~64k values; each chunk carries a Fletcher-32 checksum.
    std::vector<hsize_t> chunk = d;
    hsize_t row = 1;
    for (size_t k = 1; k < d.size(); ++k) row *= d[k];
    chunk[0] = images ? std::min<hsize_t>(d[0], 64) : std::min<hsize_t>(d[0], std::max<hsize_t>(1, 65536 / row));
    H5Pset_chunk(dcpl, int(chunk.size()), chunk.data());
    H5Pset_fletcher32(dcpl);
    if (images) H5Pset_deflate(dcpl, 4);
  }
  hid_t ds = H5Dcreate2(hid_t(file_), key.c_str(), hid_t(type), space, lcpl, dcpl, H5P_DEFAULT);
  H5Pclose(dcpl);
  herr_t st = ds >= 0 ? H5Dwrite(ds, hid_t(type), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) : -1;
  if (ds >= 0) H5Dclose(ds);
  H5Pclose(lcpl);
  H5Sclose(space);
  if (st < 0) throw H5Error(path_ + ": cannot write dataset '" + key + "'");
}

namespace {
// HDF5 reads prod(dims) values from the buffer: a vector of another size would be read past its
// end (or truncated). Refused, naming the key.
void check_extent(const std::string& file, const std::string& key, size_t size, const std::vector<int64_t>& dims) {
  int64_t want = 1;
  for (auto d : dims) want *= d;
  if (want < 0 || size_t(want) != size)
    throw H5Error(file + ": '" + key + "': " + std::to_string(size) + " values for a shape of " + std::to_string(want));
}
}  // namespace

void H5Writer::write(const std::string& key, const std::vector<float>& data, const std::vector<int64_t>& dims) {
  check_extent(path_, key, data.size(), dims);
  write_raw(key, data.data(), H5T_NATIVE_FLOAT, dims);
}
void H5Writer::write(const std::string& key, const std::vector<double>& data, const std::vector<int64_t>& dims) {
  check_extent(path_, key, data.size(), dims);
  write_raw(key, data.data(), H5T_NATIVE_DOUBLE, dims);
}
void H5Writer::write(const std::string& key, const std::vector<uint8_t>& data, const std::vector<int64_t>& dims) {
  check_extent(path_, key, data.size(), dims);
  write_raw(key, data.data(), H5T_NATIVE_UINT8, dims);
}

void H5Writer::write_bool(const std::string& key, const std::vector<uint8_t>& data, const std::vector<int64_t>& dims) {
  check_extent(path_, key, data.size(), dims);
  // h5py's own boolean type, so that h5py users get numpy bool instead of uint8 0/1.
  hid_t type = H5Tenum_create(H5T_NATIVE_INT8);
  const int8_t no = 0, yes = 1;
  H5Tenum_insert(type, "FALSE", &no);
  H5Tenum_insert(type, "TRUE", &yes);
  try {
    write_raw(key, data.data(), type, dims);
  } catch (...) {
    H5Tclose(type);
    throw;
  }
  H5Tclose(type);
}

void H5Writer::write_images(const std::string& key, const std::vector<uint8_t>& data,
                            const std::vector<int64_t>& dims) {
  write_raw(key, data.data(), H5T_NATIVE_UINT8, dims, true);
}

void H5Writer::attr(const std::string& name, const std::string& value) {
  // Fixed-length UTF-8, inside the checksummed object header. Not variable-length, although
  // h5py would return those as str (it returns bytes for these): their text lives in HDF5's
  // global heap, which has no checksum and which HDF5 1.10.8 parses unsafely — a fuzz case
  // with a few inserted bytes there hung both h5py and our reader.
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, std::max<size_t>(1, value.size()));
  H5Tset_cset(type, H5T_CSET_UTF8);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(hid_t(file_), name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  herr_t st = a >= 0 ? H5Awrite(a, type, value.c_str()) : -1;
  if (a >= 0) H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
  if (st < 0) throw H5Error(path_ + ": cannot write attribute '" + name + "'");
}

void H5Writer::attr(const std::string& name, int64_t value) {
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(hid_t(file_), name.c_str(), H5T_NATIVE_INT64, space, H5P_DEFAULT, H5P_DEFAULT);
  herr_t st = a >= 0 ? H5Awrite(a, H5T_NATIVE_INT64, &value) : -1;
  if (a >= 0) H5Aclose(a);
  H5Sclose(space);
  if (st < 0) throw H5Error(path_ + ": cannot write attribute '" + name + "'");
}

void H5Writer::close() {
  if (file_ < 0) return;
  if (in_memory_) {
    const hid_t f = hid_t(file_);
    file_ = -1;
    const bool flushed = H5Fflush(f, H5F_SCOPE_GLOBAL) >= 0;
    const ssize_t n = flushed ? H5Fget_file_image(f, nullptr, 0) : -1;
    if (n > 0) {
      image_.resize(size_t(n));
      if (H5Fget_file_image(f, image_.data(), size_t(n)) != n) image_.clear();
    }
    H5Fclose(f);
    if (image_.empty()) throw H5Error(path_ + ": cannot build the HDF5 image in memory");
    // HDF5 1.10.8's H5Fget_file_image clears the superblock's "open for writing" flags in the
    // copy but leaves the checksum of the flagged superblock (the image then fails to open:
    // "incorrect metadata checksum"): the checksum of a v2/v3 superblock is recomputed here.
    auto* b = reinterpret_cast<unsigned char*>(image_.data());
    if (image_.size() >= 48 && b[8] >= 2) {
      const size_t len = 12 + 4 * size_t(b[9]);
      if (image_.size() >= len + 4) {
        const uint32_t c = H5_checksum_metadata(b, len, 0);
        for (int k = 0; k < 4; ++k) b[len + size_t(k)] = static_cast<unsigned char>(c >> (8 * k));
      }
    }
    return;
  }
  H5Fflush(hid_t(file_), H5F_SCOPE_GLOBAL);
  H5Fclose(hid_t(file_));
  file_ = -1;
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) throw H5Error(path_ + ": cannot rename temp file: " + ec.message());
}

H5Reader::H5Reader(const std::string& path) : path_(path) {
  silence_hdf5();
  if (!std::filesystem::exists(path)) throw H5Error(path + ": file not found");
  if (!std::filesystem::is_regular_file(path))
    throw H5Error(path + ": not a regular file (a FIFO, device or directory is refused)");
  if (std::filesystem::file_size(path) == 0) throw H5Error(path + ": file is empty");
  if (H5Fis_hdf5(path.c_str()) <= 0) throw H5Error(path + ": not an HDF5 file");
  file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file_ < 0) throw H5Error(path + ": cannot open HDF5 file");
}

H5Reader::~H5Reader() {
  if (file_ >= 0) H5Fclose(hid_t(file_));
}

bool H5Reader::has(const std::string& key) const {
  return H5Lexists(hid_t(file_), key.c_str(), H5P_DEFAULT) > 0;
}

std::vector<int64_t> H5Reader::dims(const std::string& key) const {
  if (!has(key)) throw H5Error(path_ + ": missing dataset '" + key + "'");
  hid_t ds = H5Dopen2(hid_t(file_), key.c_str(), H5P_DEFAULT);
  if (ds < 0) throw H5Error(path_ + ": cannot open dataset '" + key + "'");
  hid_t space = H5Dget_space(ds);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> d(std::max(rank, 0));
  if (rank > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
  H5Sclose(space);
  H5Dclose(ds);
  return std::vector<int64_t>(d.begin(), d.end());
}

namespace {
// HDF5 returns the fill value (zeros) for storage that was never written, without an error: a
// damaged layout or chunk index would read as a dataset of zeros. Every byte must be stored:
// all chunks of a chunked dataset, the full size of a contiguous one.
void require_stored(hid_t ds, const std::string& path, const std::string& key) {
  const auto fail = [&](const std::string& why) {
    H5Dclose(ds);
    throw H5Error(path + ": dataset '" + key + "' " + why + ": damaged file");
  };
  hid_t space = H5Dget_space(ds);
  const int rank = space < 0 ? -1 : H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(size_t(std::max(rank, 0)));
  if (rank < 0 || H5Sget_simple_extent_dims(space, dims.data(), nullptr) < 0) {
    if (space >= 0) H5Sclose(space);
    fail("has an unreadable shape");
  }
  H5Sclose(space);
  hid_t dcpl = H5Dget_create_plist(ds);
  const H5D_layout_t layout = dcpl < 0 ? H5D_LAYOUT_ERROR : H5Pget_layout(dcpl);
  if (layout == H5D_CHUNKED) {
    std::vector<hsize_t> chunk(dims.size());
    const int crank = H5Pget_chunk(dcpl, int(chunk.size()), chunk.data());
    H5Pclose(dcpl);
    if (crank != rank) fail("has a chunk shape that does not match its rank");
    hsize_t expected = 1, stored = 0;
    for (size_t k = 0; k < dims.size(); ++k) {
      if (chunk[k] == 0) fail("has a zero chunk size");
      expected *= (dims[k] + chunk[k] - 1) / chunk[k];
    }
    hid_t fspace = H5Dget_space(ds);  // (H5S_ALL counts nothing in HDF5 1.10)
    herr_t st = fspace < 0 ? -1 : H5Dget_num_chunks(ds, fspace, &stored);
    // As many chunks as the shape needs, each at a distinct, aligned offset inside it (a
    // damaged index entry can point a chunk elsewhere and leave a hole of zeros).
    std::set<std::vector<hsize_t>> seen;
    for (hsize_t i = 0; st >= 0 && stored == expected && i < stored; ++i) {
      std::vector<hsize_t> off(dims.size());
      unsigned mask = 0;
      haddr_t addr = 0;
      hsize_t size = 0;
      st = H5Dget_chunk_info(ds, fspace, i, off.data(), &mask, &addr, &size);
      for (size_t k = 0; st >= 0 && k < dims.size(); ++k)
        if (off[k] >= dims[k] || off[k] % chunk[k] != 0) st = -1;
      if (st >= 0 && (mask != 0 || !seen.insert(off).second)) st = -1;
    }
    if (fspace >= 0) H5Sclose(fspace);
    if (st < 0 || stored != expected)
      fail("has " + std::to_string(stored) + " stored chunks of " + std::to_string(expected) +
           " or a chunk outside its shape");
  } else if (layout == H5D_CONTIGUOUS) {
    H5Pclose(dcpl);
    hid_t type = H5Dget_type(ds);
    hsize_t bytes = type < 0 ? 0 : H5Tget_size(type);
    if (type >= 0) H5Tclose(type);
    for (auto d : dims) bytes *= d;
    if (H5Dget_storage_size(ds) != bytes) fail("has less stored data than its shape declares");
  } else {
    if (dcpl >= 0) H5Pclose(dcpl);
    if (layout != H5D_COMPACT) fail("has an unknown storage layout");
  }
}

template <class T>
std::vector<T> read_as(hid_t file, const std::string& path, const std::string& key, hid_t mem_type, int64_t count) {
  hid_t ds = H5Dopen2(file, key.c_str(), H5P_DEFAULT);
  if (ds < 0) throw H5Error(path + ": cannot open dataset '" + key + "'");
  if (count > 0) require_stored(ds, path, key);
  std::vector<T> out(size_t(std::max<int64_t>(count, 0)));
  herr_t st = H5Dread(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  H5Dclose(ds);
  if (st < 0) throw H5Error(path + ": cannot read dataset '" + key + "' (not numbers, damaged data or checksum mismatch)");
  return out;
}
int64_t count_of(const std::vector<int64_t>& d) {
  int64_t c = 1;
  for (auto x : d) c *= x;
  return c;
}
}  // namespace

std::vector<float> H5Reader::read_float(const std::string& key) const {
  return read_as<float>(hid_t(file_), path_, key, H5T_NATIVE_FLOAT, count_of(dims(key)));
}

std::vector<uint8_t> H5Reader::read_bool(const std::string& key) const {
  const auto d = dims(key);
  hid_t ds = H5Dopen2(hid_t(file_), key.c_str(), H5P_DEFAULT);
  if (ds < 0) throw H5Error(path_ + ": cannot open dataset '" + key + "'");
  hid_t type = H5Dget_type(ds);
  H5Dclose(ds);
  if (type < 0) throw H5Error(path_ + ": dataset '" + key + "' has an unreadable type");
  if (H5Tget_class(type) != H5T_ENUM) {  // integers (format 1 wrote uint8): converted to uint8
    H5Tclose(type);
    return read_as<uint8_t>(hid_t(file_), path_, key, H5T_NATIVE_UINT8, count_of(d));
  }
  // HDF5 converts enums only to enums, by member name: read a 1-byte enum (h5py's bool) in its
  // own type, so that the raw values come back and a stray 5 is reported as 5, not converted.
  hid_t mem = H5Tget_size(type) == 1 ? H5Tget_native_type(type, H5T_DIR_ASCEND) : -1;
  H5Tclose(type);
  if (mem < 0) throw H5Error(path_ + ": dataset '" + key + "' is an enum of more than one byte, not a boolean");
  try {
    auto out = read_as<uint8_t>(hid_t(file_), path_, key, mem, count_of(d));
    H5Tclose(mem);
    return out;
  } catch (...) {
    H5Tclose(mem);
    throw;
  }
}

std::vector<uint8_t> H5Reader::read_u8(const std::string& key) const {
  const auto d = dims(key);
  hid_t ds = H5Dopen2(hid_t(file_), key.c_str(), H5P_DEFAULT);
  if (ds < 0) throw H5Error(path_ + ": cannot open dataset '" + key + "'");
  hid_t type = H5Dget_type(ds);
  const bool u8 = H5Tget_class(type) == H5T_INTEGER && H5Tget_size(type) == 1 && H5Tget_sign(type) == H5T_SGN_NONE;
  H5Tclose(type);
  H5Dclose(ds);
  if (!u8) throw H5Error(path_ + ": dataset '" + key + "' must be stored as uint8 (images are never converted)");
  std::vector<uint8_t> out(size_t(count_of(d)));
  ds = H5Dopen2(hid_t(file_), key.c_str(), H5P_DEFAULT);
  if (ds < 0) throw H5Error(path_ + ": cannot open dataset '" + key + "'");
  if (!out.empty()) require_stored(ds, path_, key);
  const herr_t st = H5Dread(ds, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  H5Dclose(ds);
  if (st < 0) throw H5Error(path_ + ": cannot read dataset '" + key + "' (damaged data or checksum mismatch)");
  return out;
}

void H5Reader::check_size(const std::string& key, int64_t elem, int64_t max_bytes) const {
  const auto d = dims(key);
  // Overflow-safe product: stop as soon as it passes the budget.
  long double bytes = (long double)elem;
  for (auto x : d) bytes *= (long double)x;
  if (bytes > (long double)max_bytes)
    throw H5Error(path_ + ": dataset '" + key + "' declares " + std::to_string((double)bytes / 1e9) +
                  " GB, more than the memory budget of " + std::to_string(double(max_bytes) / 1e9) + " GB");
  hid_t ds = H5Dopen2(hid_t(file_), key.c_str(), H5P_DEFAULT);
  if (ds < 0) throw H5Error(path_ + ": cannot open dataset '" + key + "'");
  hid_t type = H5Dget_type(ds);
  hid_t dcpl = H5Dget_create_plist(ds);
  const long double stored_expected = (bytes / elem) * (long double)H5Tget_size(type);
  // Compression makes the stored size smaller than the data; a checksum only adds 4 bytes per chunk.
  bool compressed = false;
  for (int f = 0; f < H5Pget_nfilters(dcpl); ++f) {
    unsigned flags = 0, conf = 0;
    size_t nelem = 0;
    const H5Z_filter_t id = H5Pget_filter2(dcpl, unsigned(f), &flags, &nelem, nullptr, 0, nullptr, &conf);
    compressed = compressed || id != H5Z_FILTER_FLETCHER32;
  }
  const hsize_t stored = H5Dget_storage_size(ds);
  H5Pclose(dcpl);
  H5Tclose(type);
  H5Dclose(ds);
  if (!compressed && (long double)stored < stored_expected)
    throw H5Error(path_ + ": dataset '" + key + "' declares " + std::to_string((int64_t)stored_expected) +
                  " bytes but the file stores " + std::to_string(stored) + " (truncated or forged)");
  // Deflate compresses at most ~1000:1: a compressed dataset cannot hold more than that.
  if ((long double)std::filesystem::file_size(path_) * 1100.0L < stored_expected)
    throw H5Error(path_ + ": dataset '" + key + "' declares " + std::to_string((int64_t)stored_expected) +
                  " bytes, far more than the whole file could hold");
}

bool H5Reader::is_float(const std::string& key) const {
  hid_t ds = H5Dopen2(hid_t(file_), key.c_str(), H5P_DEFAULT);
  if (ds < 0) throw H5Error(path_ + ": cannot open dataset '" + key + "'");
  hid_t type = H5Dget_type(ds);
  const bool f = H5Tget_class(type) == H5T_FLOAT;
  H5Tclose(type);
  H5Dclose(ds);
  return f;
}

bool H5Reader::is_integer(const std::string& key) const {
  hid_t ds = H5Dopen2(hid_t(file_), key.c_str(), H5P_DEFAULT);
  if (ds < 0) throw H5Error(path_ + ": cannot open dataset '" + key + "'");
  hid_t type = H5Dget_type(ds);
  const bool i = H5Tget_class(type) == H5T_INTEGER || H5Tget_class(type) == H5T_ENUM;
  H5Tclose(type);
  H5Dclose(ds);
  return i;
}

std::string H5Reader::attr_string(const std::string& name, const std::string& fallback) const {
  if (H5Aexists(hid_t(file_), name.c_str()) <= 0) return fallback;
  hid_t a = H5Aopen(hid_t(file_), name.c_str(), H5P_DEFAULT);
  if (a < 0) throw H5Error(path_ + ": cannot open attribute '" + name + "'");
  hid_t type = H5Aget_type(a);
  std::string out = fallback;
  if (type >= 0 && H5Tget_class(type) == H5T_STRING) {
    // Memory type in the file's character set (HDF5 does not convert between ASCII and UTF-8).
    hid_t mt = H5Tcopy(H5T_C_S1);
    H5Tset_cset(mt, H5Tget_cset(type));
    if (H5Tis_variable_str(type) > 0) {  // h5py's default for str (we write fixed lengths)
      H5Tset_size(mt, H5T_VARIABLE);
      char* text = nullptr;
      if (H5Aread(a, mt, &text) >= 0 && text) out = text;
      if (text) H5free_memory(text);
    } else {  // ours: fixed length (format 1 ASCII, format 2 UTF-8)
      const size_t size = H5Tget_size(type);
      if (size == 0 || size > (size_t(1) << 20)) {
        H5Tclose(mt), H5Tclose(type), H5Aclose(a);
        throw H5Error(path_ + ": attribute '" + name + "' declares a string of " + std::to_string(size) +
                      " bytes (at most 1 MB)");
      }
      std::string buf(size, '\0');
      H5Tset_size(mt, size);
      if (H5Aread(a, mt, buf.data()) >= 0) out = buf.substr(0, buf.find('\0'));
    }
    H5Tclose(mt);
  }
  if (type >= 0) H5Tclose(type);
  H5Aclose(a);
  return out;
}

}  // namespace otql
