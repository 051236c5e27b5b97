#include "montecarlo/io/h5.hpp"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <zlib.h>

#include "core/errors.hpp"
#include "montecarlo/io/study_layout.hpp"

namespace ppsim::h5 {

void silenceDiagnostics() {
  static thread_local bool silenced = false;
  if (!silenced) H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  silenced = true;
}

namespace {

std::string megabytes(double bytes) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f MB", bytes / 1e6);
  return b;
}

}  // namespace

void reserveSpace(hid_t file, const std::string& path, std::uint64_t bytes) {
  void* handle = nullptr;
  if (H5Fget_vfd_handle(file, H5P_DEFAULT, &handle) < 0 || handle == nullptr) fail("find the descriptor of " + path);
  const int fd = *static_cast<int*>(handle);
  struct stat st {};
  if (fstat(fd, &st) != 0) throw std::runtime_error("cannot stat " + path + ": " + std::strerror(errno));
  hsize_t eof = 0;
  if (H5Fget_filesize(file, &eof) < 0) fail("get the size of " + path);
  const std::uint64_t end = std::max<std::uint64_t>(eof, static_cast<std::uint64_t>(st.st_size));
  struct rlimit lim {};
  if (getrlimit(RLIMIT_FSIZE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY && end + bytes > lim.rlim_cur)
    throw NoSpace(path + ": the process's file-size limit (ulimit -f: " + megabytes(static_cast<double>(lim.rlim_cur)) +
                  ") leaves no room for the next " + megabytes(static_cast<double>(bytes)));
  const int rc = fallocate(fd, FALLOC_FL_KEEP_SIZE, static_cast<off_t>(end), static_cast<off_t>(bytes));
  if (rc == 0) return;
  const int err = errno;
  if (err == ENOSPC || err == EDQUOT || err == EFBIG)
    throw NoSpace(path + ": no space left on its disk for the next " + megabytes(static_cast<double>(bytes)) + " (" +
                  std::strerror(err) + ")");
  if (err != EOPNOTSUPP && err != ENOSYS && err != EINVAL)
    throw std::runtime_error("cannot reserve space in " + path + ": " + std::strerror(err));
  // No fallocate on this file system: the free space is the best one can know.
  struct statvfs vs {};
  const std::string folder =
      std::filesystem::path(path).parent_path().empty() ? std::string(".") : std::filesystem::path(path).parent_path().string();
  if (statvfs(folder.c_str(), &vs) == 0 &&
      static_cast<double>(vs.f_bavail) * static_cast<double>(vs.f_frsize) < static_cast<double>(bytes))
    throw NoSpace(path + ": no space left on its disk for the next " + megabytes(static_cast<double>(bytes)) + " (" +
                  megabytes(static_cast<double>(vs.f_bavail) * static_cast<double>(vs.f_frsize)) + " free)");
}

std::string describeLastError() {
  std::string innermost;
  const auto visit = [](unsigned n, const H5E_error2_t* e, void* out) -> herr_t {
    if (n == 0 && e->desc) *static_cast<std::string*>(out) = e->desc;  // walking upward, the first is the innermost
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, visit, &innermost);
  const std::string key = "error message = '";
  if (const std::size_t at = innermost.find(key); at != std::string::npos) {
    const std::size_t end = innermost.find('\'', at + key.size());
    if (end != std::string::npos) return innermost.substr(at + key.size(), end - at - key.size());
  }
  return innermost;
}

void fail(const std::string& what) {
  const std::string why = describeLastError();
  H5Eclear2(H5E_DEFAULT);
  // HDF5 found its own metadata damaged (a checksum or signature that does not match): bad input, exit 2.
  if (why.find("checksum") != std::string::npos || why.find("signature") != std::string::npos)
    throw ConfigError("HDF5: cannot " + what + " (" + why + "): the file is damaged");
  throw std::runtime_error("HDF5: cannot " + what + (why.empty() ? "" : " (" + why + ")"));
}

namespace {
hid_t check(hid_t id, const std::string& what) {
  if (id < 0) fail(what);
  return id;
}
}  // namespace

Handle::Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
Handle::Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0 && close_) close_(id_);
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
  }
  return *this;
}
Handle::~Handle() {
  if (id_ >= 0 && close_) close_(id_);
}

Handle makeGroup(hid_t parent, const std::string& path) {
  // Walk the path one component at a time (H5Lexists needs every parent to exist).
  Handle cur;
  hid_t at = parent;
  std::size_t start = 0;
  while (start < path.size()) {
    std::size_t end = path.find('/', start);
    if (end == std::string::npos) end = path.size();
    const std::string name = path.substr(start, end - start);
    start = end + 1;
    if (name.empty()) continue;
    Handle next = H5Lexists(at, name.c_str(), H5P_DEFAULT) > 0
                      ? Handle(check(H5Gopen2(at, name.c_str(), H5P_DEFAULT), "open group " + path), H5Gclose)
                      : Handle(check(H5Gcreate2(at, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group " + path),
                               H5Gclose);
    cur = std::move(next);
    at = cur.id();
  }
  return cur;
}

namespace {
void dropAttribute(hid_t obj, const std::string& name) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
}
// The memory type of variable-length strings (files written before fixed-length strings, read only).
Handle stringType() {
  Handle type(check(H5Tcopy(H5T_C_S1), "copy a type"), H5Tclose);
  H5Tset_size(type.id(), H5T_VARIABLE);
  H5Tset_cset(type.id(), H5T_CSET_UTF8);
  return type;
}

// Strings are written fixed-length (NUL-padded UTF-8): their bytes then sit in the dataset's own chunks,
// under its checksum, or in the attribute's object header (checksummed too), not in HDF5's global heap,
// whose damaged records crash H5Dread instead of failing it (issue 14).
Handle fixedStringType(std::size_t bytes) {
  Handle type(check(H5Tcopy(H5T_C_S1), "copy a type"), H5Tclose);
  H5Tset_size(type.id(), std::max<std::size_t>(bytes, 1));
  H5Tset_strpad(type.id(), H5T_STR_NULLPAD);
  H5Tset_cset(type.id(), H5T_CSET_UTF8);
  return type;
}

std::string fileNameOf(hid_t loc) {
  const ssize_t n = H5Fget_name(loc, nullptr, 0);
  if (n <= 0) return "the file";
  std::string name(static_cast<std::size_t>(n) + 1, '\0');
  H5Fget_name(loc, name.data(), name.size());
  name.resize(static_cast<std::size_t>(n));
  return name;
}

// A dataset or attribute that exists but cannot be read (a checksum mismatch, a damaged chunk): bad input,
// named, not an I/O failure of ppsim.
[[noreturn]] void failRead(hid_t loc, const std::string& what, const std::string& cause = describeLastError()) {
  throw ConfigError(fileNameOf(loc) + ": damaged: cannot read " + what + (cause.empty() ? "" : " (" + cause + ")") +
                    "; the file is not usable as it is");
}

// Chunked datasets carry HDF5's Fletcher32 checksum per chunk: a flipped bit fails the read.
void addChecksum(hid_t dcpl) {
  if (H5Pset_fletcher32(dcpl) < 0) fail("add the Fletcher32 filter");
}

// `values` as fixed-length strings of `bytes` each, in one buffer.
std::vector<char> packStrings(const std::vector<std::string>& values, std::size_t bytes) {
  std::vector<char> buf(values.size() * bytes, '\0');
  for (std::size_t i = 0; i < values.size(); ++i) values[i].copy(buf.data() + i * bytes, std::min(bytes, values[i].size()));
  return buf;
}

// Reads n strings of the string type `ftype` (fixed or variable length) with `read(memtype, buffer)`.
template <class Read>
std::vector<std::string> readStringValues(hid_t ftype, std::size_t n, Read read) {
  std::vector<std::string> out;
  if (H5Tis_variable_str(ftype) > 0) {
    Handle type = stringType();
    std::vector<char*> ptrs(n, nullptr);
    if (!read(type.id(), static_cast<void*>(ptrs.data()))) return out;
    for (char* p : ptrs) {
      out.emplace_back(p ? p : "");
      H5free_memory(p);
    }
    return out;
  }
  const std::size_t bytes = H5Tget_size(ftype);
  Handle type = fixedStringType(bytes);
  std::vector<char> buf(n * bytes);
  if (!read(type.id(), static_cast<void*>(buf.data()))) return out;
  for (std::size_t i = 0; i < n; ++i) {
    const char* p = buf.data() + i * bytes;
    out.emplace_back(p, static_cast<std::size_t>(std::find(p, p + bytes, '\0') - p));
  }
  return out;
}
}  // namespace

void writeStringAttribute(hid_t obj, const std::string& name, const std::string& value) {
  dropAttribute(obj, name);
  Handle type = fixedStringType(value.size());
  Handle space(check(H5Screate(H5S_SCALAR), "create a dataspace"), H5Sclose);
  Handle attr(check(H5Acreate2(obj, name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT), "create attribute " + name),
              H5Aclose);
  const std::vector<char> buf = packStrings({value}, std::max<std::size_t>(value.size(), 1));
  if (H5Awrite(attr.id(), type.id(), buf.data()) < 0) fail("write attribute " + name);
}

void writeDoubleAttribute(hid_t obj, const std::string& name, double value) {
  dropAttribute(obj, name);
  Handle space(check(H5Screate(H5S_SCALAR), "create a dataspace"), H5Sclose);
  Handle attr(
      check(H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, space.id(), H5P_DEFAULT, H5P_DEFAULT), "create attribute " + name),
      H5Aclose);
  if (H5Awrite(attr.id(), H5T_NATIVE_DOUBLE, &value) < 0) fail("write attribute " + name);
}

namespace {
// Dataset-creation properties of a dataset written whole: one chunk of its own shape with a checksum (none
// for an empty one, which has no data to check).
Handle wholeChunk(const std::vector<hsize_t>& dims) {
  Handle dcpl(check(H5Pcreate(H5P_DATASET_CREATE), "create properties"), H5Pclose);
  hsize_t n = dims.empty() ? 0 : 1;
  for (hsize_t x : dims) n *= x;
  if (n > 0) {
    if (H5Pset_chunk(dcpl.id(), static_cast<int>(dims.size()), dims.data()) < 0) fail("set a chunk");
    addChecksum(dcpl.id());
  }
  return dcpl;
}
}  // namespace

void writeDoubles(hid_t parent, const std::string& name, const std::vector<hsize_t>& dims, const double* data,
                  const std::string& units) {
  Handle space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "create a dataspace"), H5Sclose);
  Handle dcpl = wholeChunk(dims);
  Handle dset(check(H5Dcreate2(parent, name.c_str(), H5T_IEEE_F64LE, space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT),
                    "create dataset " + name),
              H5Dclose);
  if (H5Dwrite(dset.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) fail("write dataset " + name);
  writeStringAttribute(dset.id(), layout::kUnits, units);
}

void writeStrings(hid_t parent, const std::string& name, const std::vector<std::string>& values) {
  std::size_t bytes = 1;
  for (const auto& v : values) bytes = std::max(bytes, v.size());
  Handle type = fixedStringType(bytes);
  const hsize_t n = values.size();
  Handle space(check(H5Screate_simple(1, &n, nullptr), "create a dataspace"), H5Sclose);
  Handle dcpl = wholeChunk({n});
  Handle dset(check(H5Dcreate2(parent, name.c_str(), type.id(), space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT),
                    "create dataset " + name),
              H5Dclose);
  const std::vector<char> buf = packStrings(values, bytes);
  if (n > 0 && H5Dwrite(dset.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0) fail("write dataset " + name);
  writeStringAttribute(dset.id(), layout::kUnits, "1");
}

void writeU64Attribute(hid_t obj, const std::string& name, std::uint64_t value) {
  dropAttribute(obj, name);
  Handle space(check(H5Screate(H5S_SCALAR), "create a dataspace"), H5Sclose);
  Handle attr(
      check(H5Acreate2(obj, name.c_str(), H5T_STD_U64LE, space.id(), H5P_DEFAULT, H5P_DEFAULT), "create attribute " + name),
      H5Aclose);
  if (H5Awrite(attr.id(), H5T_NATIVE_UINT64, &value) < 0) fail("write attribute " + name);
}

bool exists(hid_t loc, const std::string& path) {
  std::string sofar;
  std::size_t start = 0;
  while (start < path.size()) {
    std::size_t end = path.find('/', start);
    if (end == std::string::npos) end = path.size();
    const std::string part = path.substr(start, end - start);
    start = end + 1;
    if (part.empty()) continue;
    sofar += (sofar.empty() ? "" : "/") + part;
    if (H5Lexists(loc, sofar.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

Handle openGroup(hid_t loc, const std::string& path) {
  return Handle(check(H5Gopen2(loc, path.c_str(), H5P_DEFAULT), "open group " + path), H5Gclose);
}

Handle openDataset(hid_t loc, const std::string& path) {
  return Handle(check(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), "open dataset " + path), H5Dclose);
}

namespace {
std::vector<hsize_t> dimsOf(hid_t dset) {
  Handle space(check(H5Dget_space(dset), "get a dataspace"), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.id());
  std::vector<hsize_t> d(static_cast<std::size_t>(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(space.id(), d.data(), nullptr);
  return d;
}
hsize_t count(const std::vector<hsize_t>& d) {
  hsize_t n = 1;
  for (hsize_t x : d) n *= x;
  return n;
}
template <class T>
std::vector<T> readAll(hid_t loc, const std::string& path, hid_t mem, std::vector<hsize_t>* dims) {
  Handle d = openDataset(loc, path);
  const auto shape = dimsOf(d.id());
  if (dims) *dims = shape;
  std::vector<T> out(count(shape));
  if (!out.empty() && H5Dread(d.id(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) failRead(loc, "/" + path);
  return out;
}
hid_t memType(Type t) {
  switch (t) {
    case Type::F64:
      return H5T_NATIVE_DOUBLE;
    case Type::U8:
      return H5T_NATIVE_UINT8;
    case Type::I64:
      return H5T_NATIVE_INT64;
    case Type::U64:
      return H5T_NATIVE_UINT64;
    case Type::String:
      break;
  }
  throw std::logic_error("memType: strings have no fixed memory type");
}
hid_t fileType(Type t) {
  switch (t) {
    case Type::F64:
      return H5T_IEEE_F64LE;
    case Type::U8:
      return H5T_STD_U8LE;
    case Type::I64:
      return H5T_STD_I64LE;
    case Type::U64:
      return H5T_STD_U64LE;
    case Type::String:
      break;
  }
  throw std::logic_error("fileType: strings have no fixed file type");
}
}  // namespace

std::vector<hsize_t> shapeOf(hid_t loc, const std::string& path) { return dimsOf(openDataset(loc, path).id()); }
std::vector<hsize_t> shapeOfDataset(hid_t dset) { return dimsOf(dset); }

namespace {
// The chunks of `dset` read as stored into `out` when they are what packCompressedDoubles writes without
// compression (little-endian doubles, row chunks, Fletcher32 the only filter): one read of each chunk into a
// buffer this thread reuses, its checksum checked here as HDF5's filter checks it; false (nothing read) for
// any other storage, which H5Dread reads.
bool readRawChunks(hid_t dset, const std::vector<hsize_t>& dims, const std::string& what, double* out) {
  if (std::endian::native != std::endian::little || dims.empty()) return false;
  Handle dcpl(H5Dget_create_plist(dset), H5Pclose);
  if (dcpl.id() < 0 || H5Pget_layout(dcpl.id()) != H5D_CHUNKED || H5Pget_nfilters(dcpl.id()) != 1) return false;
  unsigned flags = 0, cd[4];
  std::size_t ncd = 4;
  if (H5Pget_filter2(dcpl.id(), 0, &flags, &ncd, cd, 0, nullptr, nullptr) != H5Z_FILTER_FLETCHER32) return false;
  Handle type(H5Dget_type(dset), H5Tclose);
  if (type.id() < 0 || H5Tequal(type.id(), H5T_IEEE_F64LE) <= 0) return false;
  std::vector<hsize_t> cdims(dims.size());
  if (H5Pget_chunk(dcpl.id(), static_cast<int>(dims.size()), cdims.data()) != static_cast<int>(dims.size())) return false;
  hsize_t row = 1;
  for (std::size_t k = 1; k < dims.size(); ++k) {
    if (cdims[k] != dims[k]) return false;
    row *= dims[k];
  }
  const hsize_t chunk_rows = cdims[0], bytes = chunk_rows * row * 8;
  if (chunk_rows == 0) return false;
  thread_local std::vector<unsigned char> raw;
  std::vector<hsize_t> offset(dims.size(), 0);
  for (hsize_t r0 = 0; r0 < dims[0]; r0 += chunk_rows) {
    offset[0] = r0;
    hsize_t size = 0;
    if (H5Dget_chunk_storage_size(dset, offset.data(), &size) < 0) failRead(dset, what);
    if (size != bytes + 4) return false;  // not a chunk of ours: H5Dread reads it all (over any copied)
    raw.resize(size);
    std::uint32_t mask = 0;
    if (H5Dread_chunk(dset, H5P_DEFAULT, offset.data(), &mask, raw.data()) < 0) failRead(dset, what);
    if (mask != 0) return false;
    std::uint32_t stored = 0;
    for (int k = 0; k < 4; ++k) stored |= static_cast<std::uint32_t>(raw[bytes + static_cast<std::size_t>(k)]) << (8 * k);
    if (fletcher32(raw.data(), bytes) != stored) failRead(dset, what, "data error detected by Fletcher32 checksum");
    std::memcpy(out + r0 * row, raw.data(), std::min(chunk_rows, dims[0] - r0) * row * 8);
  }
  return true;
}
}  // namespace

void readDoublesInto(hid_t dset, const std::string& what, double* out) {
  if (readRawChunks(dset, dimsOf(dset), what, out)) return;
  if (H5Dread(dset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) failRead(dset, what);
}

std::vector<double> readDoubles(hid_t loc, const std::string& path, std::vector<hsize_t>* dims) {
  return readAll<double>(loc, path, H5T_NATIVE_DOUBLE, dims);
}

std::vector<std::uint8_t> readU8(hid_t loc, const std::string& path) {
  return readAll<std::uint8_t>(loc, path, H5T_NATIVE_UINT8, nullptr);
}

std::vector<std::int64_t> readI64(hid_t loc, const std::string& path) {
  return readAll<std::int64_t>(loc, path, H5T_NATIVE_INT64, nullptr);
}

std::vector<std::string> readStrings(hid_t loc, const std::string& path) {
  Handle d = openDataset(loc, path);
  const hsize_t n = count(dimsOf(d.id()));
  Handle ftype(check(H5Dget_type(d.id()), "get the type of " + path), H5Tclose);
  if (H5Tget_class(ftype.id()) != H5T_STRING) throw ConfigError(fileNameOf(loc) + ": /" + path + ": expected strings");
  if (n == 0) return {};
  std::string cause;  // taken at once: closing the memory type empties the error stack
  std::vector<std::string> out = readStringValues(ftype.id(), n, [&](hid_t mem, void* buf) {
    const bool ok = H5Dread(d.id(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) >= 0;
    if (!ok) cause = describeLastError();
    return ok;
  });
  if (out.size() != n) failRead(loc, "/" + path, cause);
  return out;
}

bool hasAttribute(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

std::string readStringAttribute(hid_t obj, const std::string& name) {
  Handle attr(check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "open attribute " + name), H5Aclose);
  Handle ftype(check(H5Aget_type(attr.id()), "get the type of attribute " + name), H5Tclose);
  Handle space(check(H5Aget_space(attr.id()), "get a dataspace"), H5Sclose);
  if (H5Tget_class(ftype.id()) != H5T_STRING || H5Sget_simple_extent_npoints(space.id()) != 1)
    throw ConfigError(fileNameOf(obj) + ": attribute " + name + ": expected one string");
  std::string cause;  // taken at once: closing the memory type empties the error stack
  std::vector<std::string> v = readStringValues(ftype.id(), 1, [&](hid_t mem, void* buf) {
    const bool ok = H5Aread(attr.id(), mem, buf) >= 0;
    if (!ok) cause = describeLastError();
    return ok;
  });
  if (v.size() != 1) failRead(obj, "attribute " + name, cause);
  return v[0];
}

double readDoubleAttribute(hid_t obj, const std::string& name) {
  Handle attr(check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "open attribute " + name), H5Aclose);
  double v = 0.0;
  if (H5Aread(attr.id(), H5T_NATIVE_DOUBLE, &v) < 0) failRead(obj, "attribute " + name);
  return v;
}

std::uint64_t readU64Attribute(hid_t obj, const std::string& name) {
  Handle attr(check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "open attribute " + name), H5Aclose);
  std::uint64_t v = 0;
  if (H5Aread(attr.id(), H5T_NATIVE_UINT64, &v) < 0) failRead(obj, "attribute " + name);
  return v;
}

void writeScalar(hid_t parent, const std::string& name, double value, const std::string& units) {
  Handle space(check(H5Screate(H5S_SCALAR), "create a dataspace"), H5Sclose);
  Handle dset(check(H5Dcreate2(parent, name.c_str(), H5T_IEEE_F64LE, space.id(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                    "create dataset " + name),
              H5Dclose);
  if (H5Dwrite(dset.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &value) < 0) fail("write dataset " + name);
  writeStringAttribute(dset.id(), layout::kUnits, units);
}

bool isGroup(hid_t loc, const std::string& path) {
  Handle obj(check(H5Oopen(loc, path.c_str(), H5P_DEFAULT), "open " + path), H5Oclose);
  return H5Iget_type(obj.id()) == H5I_GROUP;
}

std::vector<std::string> listGroup(hid_t loc, const std::string& path) {
  Handle g = openGroup(loc, path);
  std::vector<std::string> out;
  H5Literate(
      g.id(), H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->emplace_back(name);
        return 0;
      },
      &out);
  return out;
}

void removeLink(hid_t loc, const std::string& path) {
  if (H5Ldelete(loc, path.c_str(), H5P_DEFAULT) < 0) fail("remove " + path);
}

void copyObject(hid_t src, const std::string& from, hid_t dst, const std::string& to) {
  if (H5Ocopy(src, from.c_str(), dst, to.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0) {
    const std::string cause = describeLastError();
    // A source that fails its checksums is damaged input; anything else is a failure to write.
    if (cause.find("checksum") != std::string::npos) failRead(src, "/" + from, cause);
    fail("copy " + from + " to " + to);
  }
}

void createTable(hid_t parent, const std::string& name, Type type, hsize_t rows, hsize_t cols, const std::string& units,
                 bool growable_cols, hsize_t chunk_rows, hsize_t inner) {
  const int rank = inner > 0 ? 3 : cols == 0 && !growable_cols ? 1 : 2;
  const hsize_t dims[3] = {rows, cols, inner};
  const hsize_t maxdims[3] = {rows, growable_cols ? H5S_UNLIMITED : cols, inner};
  Handle space(check(H5Screate_simple(rank, dims, maxdims), "create a dataspace"), H5Sclose);
  Handle dcpl(check(H5Pcreate(H5P_DATASET_CREATE), "create properties"), H5Pclose);
  H5Pset_obj_track_times(dcpl.id(), false);
  Handle strtype;
  hid_t ftype;
  if (type == Type::String) {
    strtype = fixedStringType(kTableStringBytes);
    ftype = strtype.id();
  } else {
    ftype = fileType(type);
  }
  if (type == Type::F64) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    H5Pset_fill_value(dcpl.id(), H5T_NATIVE_DOUBLE, &nan);
  }
  // Chunked, with a checksum per chunk. Growable tables grow by columns, a chunk a column; fixed ones have
  // chunks of whole rows of about 64 KiB (a batch rewrites the few chunks its rows fall in).
  if (rows > 0) {
    if (growable_cols) {
      const hsize_t chunk[3] = {std::max<hsize_t>(1, std::min(rows, chunk_rows)), 1, std::max<hsize_t>(inner, 1)};
      H5Pset_chunk(dcpl.id(), rank, chunk);
    } else {
      const hsize_t row_bytes = std::max<hsize_t>(1, cols) * std::max<hsize_t>(1, inner) *
                                (type == Type::String ? kTableStringBytes
                                 : type == Type::U8   ? 1
                                                      : 8);
      const hsize_t chunk[3] = {std::clamp<hsize_t>((64 << 10) / row_bytes, 1, rows), cols, inner};
      H5Pset_chunk(dcpl.id(), rank, chunk);
    }
    addChecksum(dcpl.id());
  }
  H5Pset_alloc_time(dcpl.id(), H5D_ALLOC_TIME_EARLY);
  H5Pset_fill_time(dcpl.id(), H5D_FILL_TIME_ALLOC);
  Handle dset(
      check(H5Dcreate2(parent, name.c_str(), ftype, space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT), "create dataset " + name),
      H5Dclose);
  writeStringAttribute(dset.id(), layout::kUnits, units);
}

void growColumns(hid_t parent, const std::string& name, hsize_t cols) {
  Handle d = openDataset(parent, name);
  auto dims = dimsOf(d.id());
  if (dims.size() < 2) throw std::logic_error("growColumns: not a table");
  if (dims[1] >= cols) return;
  dims[1] = cols;
  if (H5Dset_extent(d.id(), dims.data()) < 0) fail("extend " + name);
}

void createGrowingStrings(hid_t parent, const std::string& name) {
  const hsize_t dims = 0, maxdims = H5S_UNLIMITED, chunk = 64;
  Handle space(check(H5Screate_simple(1, &dims, &maxdims), "create a dataspace"), H5Sclose);
  Handle dcpl(check(H5Pcreate(H5P_DATASET_CREATE), "create properties"), H5Pclose);
  H5Pset_obj_track_times(dcpl.id(), false);
  H5Pset_chunk(dcpl.id(), 1, &chunk);
  addChecksum(dcpl.id());
  Handle type = fixedStringType(kTableStringBytes);
  Handle dset(check(H5Dcreate2(parent, name.c_str(), type.id(), space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT),
                    "create dataset " + name),
              H5Dclose);
  writeStringAttribute(dset.id(), layout::kUnits, "1");
}

void appendStrings(hid_t parent, const std::string& name, const std::vector<std::string>& values) {
  if (values.empty()) return;
  // Names are appended (key-time names): writeStringRows would cut a longer one, which would make it another
  // name. Refused instead, before the table grows.
  for (const std::string& v : values)
    if (v.size() > kTableStringBytes)
      throw std::runtime_error("cannot store the name \"" + v.substr(0, 40) + "…\" in " + name + ": longer than " +
                               std::to_string(kTableStringBytes) + " bytes");
  hsize_t n = 0;
  {
    Handle d = openDataset(parent, name);
    n = dimsOf(d.id())[0];
    const hsize_t grown = n + values.size();
    if (H5Dset_extent(d.id(), &grown) < 0) fail("extend " + name);
  }
  writeStringRows(parent, name, n, values);
}

void writeRows(hid_t parent, const std::string& name, Type type, hsize_t row0, hsize_t nrows, const void* data) {
  if (nrows == 0) return;
  Handle d = openDataset(parent, name);
  const auto dims = dimsOf(d.id());
  std::vector<hsize_t> start(dims.size(), 0), cnt = dims;
  start[0] = row0;
  cnt[0] = nrows;
  Handle fspace(check(H5Dget_space(d.id()), "get a dataspace"), H5Sclose);
  H5Sselect_hyperslab(fspace.id(), H5S_SELECT_SET, start.data(), nullptr, cnt.data(), nullptr);
  Handle mspace(check(H5Screate_simple(static_cast<int>(cnt.size()), cnt.data(), nullptr), "create a dataspace"), H5Sclose);
  if (H5Dwrite(d.id(), memType(type), mspace.id(), fspace.id(), H5P_DEFAULT, data) < 0) fail("write rows of " + name);
}

void writeStringRows(hid_t parent, const std::string& name, hsize_t row0, const std::vector<std::string>& values) {
  if (values.empty()) return;
  Handle d = openDataset(parent, name);
  const hsize_t start = row0, cnt = values.size();
  Handle fspace(check(H5Dget_space(d.id()), "get a dataspace"), H5Sclose);
  H5Sselect_hyperslab(fspace.id(), H5S_SELECT_SET, &start, nullptr, &cnt, nullptr);
  Handle mspace(check(H5Screate_simple(1, &cnt, nullptr), "create a dataspace"), H5Sclose);
  Handle ftype(check(H5Dget_type(d.id()), "get the type of " + name), H5Tclose);
  const std::size_t bytes = H5Tget_size(ftype.id());
  // A longer string (a failure reason with a long path, say) is cut at a character boundary, marked "...".
  std::vector<std::string> cut = values;
  for (std::string& v : cut) {
    if (v.size() <= bytes) continue;
    std::size_t end = bytes - 3;
    while (end > 0 && (static_cast<unsigned char>(v[end]) & 0xC0) == 0x80) --end;
    v = v.substr(0, end) + "...";
  }
  Handle type = fixedStringType(bytes);
  const std::vector<char> buf = packStrings(cut, bytes);
  if (H5Dwrite(d.id(), type.id(), mspace.id(), fspace.id(), H5P_DEFAULT, buf.data()) < 0) fail("write rows of " + name);
}

namespace {
// The level HDF5's own deflate filter writes with (writeCompressedDoubles), and the one the packed chunks
// declare; the packed chunks themselves are deflated with zlib's run-length strategy (packCompressedDoubles).
constexpr int kDeflateLevel = 4;
std::vector<hsize_t> trajectoryChunk(const std::vector<hsize_t>& dims) {
  std::vector<hsize_t> chunk = dims;
  chunk[0] = std::min<hsize_t>(dims[0], 4096);
  return chunk;
}
}  // namespace

void writeCompressedDoubles(hid_t parent, const std::string& name, const std::vector<hsize_t>& dims, const double* data,
                            const std::string& units) {
  Handle space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "create a dataspace"), H5Sclose);
  Handle dcpl(check(H5Pcreate(H5P_DATASET_CREATE), "create properties"), H5Pclose);
  H5Pset_obj_track_times(dcpl.id(), false);
  if (count(dims) > 0) {
    const std::vector<hsize_t> chunk = trajectoryChunk(dims);
    H5Pset_chunk(dcpl.id(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_shuffle(dcpl.id());
    H5Pset_filter(dcpl.id(), H5Z_FILTER_DEFLATE, H5Z_FLAG_OPTIONAL, 1, std::vector<unsigned>{kDeflateLevel}.data());
    addChecksum(dcpl.id());
  }
  Handle dset(check(H5Dcreate2(parent, name.c_str(), H5T_IEEE_F64LE, space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT),
                    "create dataset " + name),
              H5Dclose);
  if (count(dims) > 0 && H5Dwrite(dset.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    fail("write dataset " + name);
  writeStringAttribute(dset.id(), layout::kUnits, units);
}

std::uint32_t fletcher32(const unsigned char* d, std::size_t len) {
  // H5_checksum_fletcher32's sums, a block of up to 360 words at a time: over the block's words w_1 … w_t,
  // sum1 grows by A = sum w_j and sum2 by t·sum1 + sum (t − j + 1)·w_j = t·sum1 + (t + 1)·A − sum j·w_j, all in
  // 32-bit unsigned arithmetic as HDF5 adds them (mod 2^32 either way), so the result is its to the bit; the
  // two sums of a block vectorise where the word-by-word recurrence does not.
  std::uint32_t sum1 = 0, sum2 = 0;
  for (std::size_t words = len / 2; words > 0;) {
    const std::size_t t = std::min<std::size_t>(words, 360);
    words -= t;
    std::uint32_t a = 0, jw = 0;
    for (std::size_t j = 0; j < t; ++j) {
      const std::uint32_t w = (static_cast<std::uint32_t>(d[2 * j]) << 8) | d[2 * j + 1];
      a += w;
      jw += static_cast<std::uint32_t>(j + 1) * w;
    }
    d += 2 * t;
    const auto tt = static_cast<std::uint32_t>(t);
    sum2 += tt * sum1 + (tt + 1) * a - jw;
    sum1 += a;
    sum1 = (sum1 & 0xffff) + (sum1 >> 16);
    sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  }
  if (len % 2) {
    sum1 += static_cast<std::uint32_t>(*d) << 8;
    sum2 += sum1;
    sum1 = (sum1 & 0xffff) + (sum1 >> 16);
    sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  }
  sum1 = (sum1 & 0xffff) + (sum1 >> 16);
  sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  return (sum2 << 16) | sum1;
}

namespace {
// HDF5's Fletcher32 filter on write: the checksum of the chunk's bytes (as 16-bit big-endian words, a
// trailing odd byte the high half of one more, sums folded every 360 words), appended as 4 little-endian
// bytes. H5Dread checks it; a packed chunk that got it wrong would fail every read (tested by every test
// that reads a kept trajectory, and against the word-by-word rule in test_study_layout).
void appendFletcher32(std::vector<unsigned char>& chunk) {
  const std::uint32_t f = fletcher32(chunk.data(), chunk.size());
  for (int k = 0; k < 4; ++k) chunk.push_back(static_cast<unsigned char>(f >> (8 * k)));
}
}  // namespace

const char* compressionName(Compression c) {
  switch (c) {
    case Compression::None:
      return "none";
    case Compression::Rle:
      return "rle";
    case Compression::Deflate:
      return "deflate";
  }
  return "none";
}

bool compressionFromName(const std::string& name, Compression& out) {
  for (Compression c : {Compression::None, Compression::Rle, Compression::Deflate})
    if (name == compressionName(c)) {
      out = c;
      return true;
    }
  return false;
}

namespace {
// One zlib stream per thread and setting, reset for each chunk: its state (some 270 kB) is made once, not per
// dataset.
struct Deflater {
  z_stream s{};
  bool ok;
  Deflater(int level, int strategy) : ok(deflateInit2(&s, level, Z_DEFLATED, 15, 8, strategy) == Z_OK) {}
  ~Deflater() {
    if (ok) deflateEnd(&s);
  }
  Deflater(const Deflater&) = delete;
  Deflater& operator=(const Deflater&) = delete;
};

z_stream& deflaterFor(Compression c, const std::string& path) {
  // Rle: the run-length strategy (Z_RLE: matches at distance 1 only, then Huffman codes): the shuffled byte
  // planes of smooth signals are runs of equal bytes (signs, exponents, a constant column) and near-random low
  // mantissa bytes, on which LZ77's match search spends most of its time for nothing. Measured on the kept
  // trajectories of configs/examples/single_canopy_descent.toml: packing 1.6x faster than level 4, files 16 %
  // larger (bench/README.md, "Outputs and the single-canopy case"). Any inflate reads either.
  thread_local Deflater rle(1, Z_RLE), level4(kDeflateLevel, Z_DEFAULT_STRATEGY);
  Deflater& d = c == Compression::Deflate ? level4 : rle;
  if (!d.ok) throw std::runtime_error("zlib: cannot start deflate for " + path);
  return d.s;
}
}  // namespace

namespace {
// A packed dataset's description, before its chunks: the chunk shape of a trajectory dataset unless it is empty.
PackedDataset startPacked(const std::string& path, const std::vector<hsize_t>& dims, const std::string& units,
                          Compression compression) {
  PackedDataset p;
  p.path = path;
  p.dims = dims;
  p.units = units;
  p.compression = compression;
  if (count(dims) != 0) p.chunk = trajectoryChunk(dims);
  return p;
}
}  // namespace

PackedDataset packCompressedDoubles(const std::string& path, const std::vector<hsize_t>& dims, const double* data,
                                    const std::string& units, Compression compression) {
  PackedDataset p = startPacked(path, dims, units, compression);
  if (count(dims) == 0) return p;
  hsize_t row = 1;  // elements per row
  for (std::size_t k = 1; k < dims.size(); ++k) row *= dims[k];
  const hsize_t chunk_rows = p.chunk[0], chunk_elems = chunk_rows * row;
  static_assert(sizeof(double) == 8);
  const bool little = std::endian::native == std::endian::little;
  for (hsize_t r0 = 0; r0 < dims[0]; r0 += chunk_rows) {
    // An edge chunk is stored whole: the rows past the end are zero.
    const hsize_t n = std::min(chunk_rows, dims[0] - r0) * row;
    std::vector<hsize_t> off(dims.size(), 0);
    off[0] = r0;
    p.offsets.push_back(off);
    if (compression == Compression::None && little) {
      // The chunk is the elements' bytes (H5T_IEEE_F64LE), then the checksum: no filter but Fletcher32.
      std::vector<unsigned char> c;
      c.reserve(chunk_elems * 8 + 4);
      const auto* from = reinterpret_cast<const unsigned char*>(data + r0 * row);
      c.assign(from, from + n * 8);
      c.resize(chunk_elems * 8, 0);  // an edge chunk's rows past the end
      p.chunks.push_back(std::move(c));
      p.masks.push_back(0);
      appendFletcher32(p.chunks.back());
      continue;
    }
    thread_local std::vector<double> block;
    thread_local std::vector<unsigned char> shuffled, z;
    block.assign(chunk_elems, 0.0);
    std::copy(data + r0 * row, data + r0 * row + n, block.begin());
    shuffled.resize(chunk_elems * 8);
    const auto* bytes = reinterpret_cast<const unsigned char*>(block.data());
    if (compression == Compression::None) {  // a big-endian machine: the bytes of each element reversed
      for (hsize_t i = 0; i < chunk_elems; ++i)
        for (hsize_t j = 0; j < 8; ++j) shuffled[i * 8 + j] = bytes[i * 8 + 7 - j];
      p.chunks.push_back(shuffled);
      p.masks.push_back(0);
      appendFletcher32(p.chunks.back());
      continue;
    }
    // H5Z shuffle: byte j of element i goes to j * n_elements + i.
    for (hsize_t i = 0; i < chunk_elems; ++i)
      for (hsize_t j = 0; j < 8; ++j) shuffled[j * chunk_elems + i] = bytes[i * 8 + j];
    z_stream& zs = deflaterFor(compression, path);
    z.resize(deflateBound(&zs, static_cast<uLong>(shuffled.size())));
    if (deflateReset(&zs) != Z_OK) throw std::runtime_error("zlib: cannot compress a chunk of " + path);
    zs.next_in = shuffled.data();
    zs.avail_in = static_cast<uInt>(shuffled.size());
    zs.next_out = z.data();
    zs.avail_out = static_cast<uInt>(z.size());
    if (deflate(&zs, Z_FINISH) != Z_STREAM_END) throw std::runtime_error("zlib: cannot compress a chunk of " + path);
    const std::size_t size = zs.total_out;
    if (size < shuffled.size()) {
      p.chunks.emplace_back(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(size));
      p.masks.push_back(0);
    } else {  // deflate skipped for this chunk (filter 1 of the pipeline): as HDF5 does with an optional filter
      p.chunks.push_back(shuffled);
      p.masks.push_back(2);
    }
    appendFletcher32(p.chunks.back());  // the last filter of the pipeline (2), as H5Z's Fletcher32 writes it
  }
  return p;
}

PackedDataset packColumns(const std::string& path, const std::vector<hsize_t>& dims, const double* rows, std::size_t stride,
                          const int* cols, const std::string& units, Compression compression) {
  const hsize_t n = dims.empty() ? 0 : dims[0], width = dims.size() > 1 ? dims[1] : 1;
  const auto element = [&](hsize_t r, hsize_t j) { return rows + r * stride + static_cast<std::size_t>(cols[j]); };
  if (compression != Compression::None || std::endian::native != std::endian::little) {
    thread_local std::vector<double> gathered;  // the columns side by side, as packCompressedDoubles takes them
    gathered.resize(n * width);
    for (hsize_t r = 0; r < n; ++r)
      for (hsize_t j = 0; j < width; ++j) gathered[r * width + j] = *element(r, j);
    return packCompressedDoubles(path, dims, gathered.data(), units, compression);
  }
  PackedDataset p = startPacked(path, dims, units, compression);
  if (count(dims) == 0) return p;
  const hsize_t chunk_rows = p.chunk[0];
  for (hsize_t r0 = 0; r0 < n; r0 += chunk_rows) {
    std::vector<hsize_t> off(dims.size(), 0);
    off[0] = r0;
    p.offsets.push_back(std::move(off));
    // The elements' bytes (H5T_IEEE_F64LE) straight from the rows, an edge chunk's rows past the end zero,
    // then the checksum: the chunk packCompressedDoubles makes of the same values, without the copy between.
    const std::size_t bytes = chunk_rows * width * 8;
    std::vector<unsigned char> c(bytes + 4);
    unsigned char* to = c.data();
    for (hsize_t r = r0, end = std::min(n, r0 + chunk_rows); r < end; ++r)
      for (hsize_t j = 0; j < width; ++j, to += 8) std::memcpy(to, element(r, j), 8);
    const std::uint32_t f = fletcher32(c.data(), bytes);
    for (int k = 0; k < 4; ++k) c[bytes + static_cast<std::size_t>(k)] = static_cast<unsigned char>(f >> (8 * k));
    p.chunks.push_back(std::move(c));
    p.masks.push_back(0);
  }
  return p;
}

void writePacked(hid_t parent, const PackedDataset& p) {
  const std::size_t slash = p.path.rfind('/');
  if (slash == std::string::npos) {
    writePackedAt(parent, p.path, p);
    return;
  }
  const Handle group = makeGroup(parent, p.path.substr(0, slash));
  writePackedAt(group.id(), p.path.substr(slash + 1), p);
}

void writePackedAt(hid_t at, const std::string& name, const PackedDataset& p) {
  Handle space(check(H5Screate_simple(static_cast<int>(p.dims.size()), p.dims.data(), nullptr), "create a dataspace"), H5Sclose);
  Handle dcpl(check(H5Pcreate(H5P_DATASET_CREATE), "create properties"), H5Pclose);
  H5Pset_obj_track_times(dcpl.id(), false);
  if (!p.chunk.empty()) {
    H5Pset_chunk(dcpl.id(), static_cast<int>(p.chunk.size()), p.chunk.data());
    if (p.compression != Compression::None) {
      H5Pset_shuffle(dcpl.id());
      H5Pset_filter(dcpl.id(), H5Z_FILTER_DEFLATE, H5Z_FLAG_OPTIONAL, 1, std::vector<unsigned>{kDeflateLevel}.data());
    }
    addChecksum(dcpl.id());  // the packed chunks end with their checksum (appendFletcher32)
  }
  Handle dset(check(H5Dcreate2(at, name.c_str(), H5T_IEEE_F64LE, space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT),
                    "create dataset " + p.path),
              H5Dclose);
  for (std::size_t c = 0; c < p.chunks.size(); ++c)
    if (H5Dwrite_chunk(dset.id(), H5P_DEFAULT, p.masks[c], p.offsets[c].data(), p.chunks[c].size(), p.chunks[c].data()) < 0)
      fail("write a chunk of " + p.path);
  // A new dataset has no attribute to replace (writeStringAttribute would look for one first).
  Handle type = fixedStringType(p.units.size());
  Handle aspace(check(H5Screate(H5S_SCALAR), "create a dataspace"), H5Sclose);
  Handle attr(check(H5Acreate2(dset.id(), layout::kUnits, type.id(), aspace.id(), H5P_DEFAULT, H5P_DEFAULT),
                    "create attribute " + std::string(layout::kUnits)),
              H5Aclose);
  const std::vector<char> buf = packStrings({p.units}, std::max<std::size_t>(p.units.size(), 1));
  if (H5Awrite(attr.id(), type.id(), buf.data()) < 0) fail("write attribute " + std::string(layout::kUnits));
}

Handle makeFileAccess() {
  Handle fapl(check(H5Pcreate(H5P_FILE_ACCESS), "create file-access properties"), H5Pclose);
  H5AC_cache_config_t mdc;
  mdc.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  H5Pget_mdc_config(fapl.id(), &mdc);
  // No metadata reaches the file between two flushes: a fixed-size cache that never evicts (it grows
  // while a batch is written; the writer closes and reopens the file after each batch to empty it).
  mdc.set_initial_size = true;
  mdc.initial_size = 32 * 1024 * 1024;
  mdc.max_size = std::max<std::size_t>(mdc.max_size, mdc.initial_size);
  mdc.min_size = std::min<std::size_t>(mdc.min_size, mdc.initial_size);
  mdc.incr_mode = H5C_incr__off;
  mdc.flash_incr_mode = H5C_flash_incr__off;
  mdc.decr_mode = H5C_decr__off;
  mdc.evictions_enabled = false;
  if (H5Pset_mdc_config(fapl.id(), &mdc) < 0) fail("configure the metadata cache");
  return fapl;
}

Handle makeFileCreate() {
  Handle fcpl(check(H5Pcreate(H5P_FILE_CREATE), "create file-creation properties"), H5Pclose);
  // Space is never reused: what the last flush left on disk is never overwritten by a later allocation.
  if (H5Pset_file_space_strategy(fcpl.id(), H5F_FSPACE_STRATEGY_AGGR, false, 1) < 0) fail("set the file-space strategy");
  return fcpl;
}

AtomicFile::AtomicFile(const std::string& path) : path_(path), partial_(path + ".partial") {
  silenceDiagnostics();
  file_ = Handle(check(H5Fcreate(partial_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "create " + partial_), H5Fclose);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    file_ = Handle();
    std::remove(partial_.c_str());
  }
}

void AtomicFile::commit() {
  if (H5Fflush(file_.id(), H5F_SCOPE_GLOBAL) < 0) fail("flush " + partial_);
  file_ = Handle();
  if (std::rename(partial_.c_str(), path_.c_str()) != 0) throw std::runtime_error("cannot rename " + partial_ + " to " + path_);
  committed_ = true;
}

}  // namespace ppsim::h5
