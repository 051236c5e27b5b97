// Thin RAII wrappers over the HDF5 C API: files, groups, datasets of doubles with a `units`
// attribute, string attributes. Files are written to "<path>.partial" and renamed into place on
// commit(), so a reader never sees a half-written file.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <hdf5.h>

namespace ppsim::h5 {

// HDF5 prints its whole error stack to stderr by default (10-200 lines of "HDF5-DIAG"); ppsim turns it off
// and puts the innermost cause into one line instead. silenceDiagnostics() turns the printing off for the
// calling thread (HDF5's error stacks are per thread); every file-opening function here calls it, and the
// CLI at start. fail() throws std::runtime_error("HDF5: cannot <what> (<the innermost cause>)"), or ConfigError
// (bad input) when the cause is a checksum or signature of the file that does not match: a damaged file.
void silenceDiagnostics();
// The innermost entry of the calling thread's HDF5 error stack, shortened to the system's message when
// there is one ("No such file or directory"); empty when the stack is empty.
std::string describeLastError();
[[noreturn]] void fail(const std::string& what);

// The disk, or the process's file-size limit (RLIMIT_FSIZE), has no room for what is about to be written.
// Thrown by reserveSpace before anything is written: the file is as it was.
struct NoSpace : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// Makes room for `bytes` more past the end of the open file `file` (named `path` in messages), so that the
// writes and the flush that follow cannot meet a full disk half-way (HDF5 cannot recover a file whose
// metadata flush failed half-way): fallocate with FALLOC_FL_KEEP_SIZE, which allocates the blocks without
// growing the file, where the file system has it; else a check of the free space (statvfs). Throws NoSpace
// when there is no room.
void reserveSpace(hid_t file, const std::string& path, std::uint64_t bytes);

class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t));
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept;
  Handle& operator=(Handle&& o) noexcept;
  ~Handle();
  hid_t id() const { return id_; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// The bytes of a string in a table of strings (createTable of Type::String, createGrowingStrings): names
// and failure reasons; a longer one is cut and marked "..." when written.
inline constexpr std::size_t kTableStringBytes = 256;

// Creates or opens the group at `path` (parents created as needed).
Handle makeGroup(hid_t parent, const std::string& path);
// A dataset of doubles with shape `dims` (row-major data), with attribute units.
void writeDoubles(hid_t parent, const std::string& name, const std::vector<hsize_t>& dims, const double* data,
                  const std::string& units);
void writeStrings(hid_t parent, const std::string& name, const std::vector<std::string>& values);
// Attributes are replaced if they exist.
void writeStringAttribute(hid_t obj, const std::string& name, const std::string& value);
void writeDoubleAttribute(hid_t obj, const std::string& name, double value);
void writeU64Attribute(hid_t obj, const std::string& name, std::uint64_t value);

// --- Reading, and the incremental writing of a study (montecarlo/study_file.cpp) ---

// Whether every component of `path` exists below `loc`.
bool exists(hid_t loc, const std::string& path);
Handle openGroup(hid_t loc, const std::string& path);
Handle openDataset(hid_t loc, const std::string& path);
// The shape of a dataset.
std::vector<hsize_t> shapeOf(hid_t loc, const std::string& path);
std::vector<hsize_t> shapeOfDataset(hid_t dset);  // of an open dataset
// Reads the whole of the open dataset `dset` as doubles into `out` (room for all its elements); a read that
// fails is a damaged file, named by `what` ("/trajectories/3/t"), as readDoubles reports it. Uncompressed packed
// chunks (packCompressedDoubles, Compression::None) are read as stored and their checksums checked here.
void readDoublesInto(hid_t dset, const std::string& what, double* out);
std::vector<double> readDoubles(hid_t loc, const std::string& path, std::vector<hsize_t>* dims = nullptr);
std::vector<std::uint8_t> readU8(hid_t loc, const std::string& path);
std::vector<std::int64_t> readI64(hid_t loc, const std::string& path);
std::vector<std::string> readStrings(hid_t loc, const std::string& path);
bool hasAttribute(hid_t obj, const std::string& name);
std::string readStringAttribute(hid_t obj, const std::string& name);
double readDoubleAttribute(hid_t obj, const std::string& name);
std::uint64_t readU64Attribute(hid_t obj, const std::string& name);
// A scalar dataset (h5py: f[name][()]) with attribute units.
void writeScalar(hid_t parent, const std::string& name, double value, const std::string& units);
bool isGroup(hid_t loc, const std::string& path);
// Names of the links in a group, in name order.
std::vector<std::string> listGroup(hid_t loc, const std::string& path);
void removeLink(hid_t loc, const std::string& path);
// Copies the object (a group with everything below it, or a dataset) at `from` below `src` to `to` below
// `dst` (which must not exist yet): its data as stored, chunks still compressed, and its attributes.
void copyObject(hid_t src, const std::string& from, hid_t dst, const std::string& to);

// Element types of the tables below.
enum class Type { F64, U8, I64, U64, String };

// A table of `rows` × `cols` (cols = 0: a 1-D dataset of `rows`) whose rows are written later. With
// growable_cols = false it is contiguous and allocated at creation, filled with `fill` (NaN for F64, 0 for
// the integers, "" for String), so writing rows changes no metadata. With growable_cols = true it is
// chunked (chunk_rows × 1) with an unlimited column dimension (growColumns).
// inner > 0 adds a third dimension (rows × cols × inner: a vector per cell).
void createTable(hid_t parent, const std::string& name, Type type, hsize_t rows, hsize_t cols, const std::string& units,
                 bool growable_cols = false, hsize_t chunk_rows = 1024, hsize_t inner = 0);
void growColumns(hid_t parent, const std::string& name, hsize_t cols);
// A 1-D dataset of strings that grows (chunked, unlimited); appendStrings adds at its end.
void createGrowingStrings(hid_t parent, const std::string& name);
void appendStrings(hid_t parent, const std::string& name, const std::vector<std::string>& values);
// Writes rows [row0, row0 + nrows) from row-major `data` (nrows × cols of the table's element type:
// double, uint8_t, int64_t, uint64_t).
void writeRows(hid_t parent, const std::string& name, Type type, hsize_t row0, hsize_t nrows, const void* data);
void writeStringRows(hid_t parent, const std::string& name, hsize_t row0, const std::vector<std::string>& values);
// A chunked, shuffled and deflated dataset of doubles (trajectories), with attribute units.
void writeCompressedDoubles(hid_t parent, const std::string& name, const std::vector<hsize_t>& dims, const double* data,
                            const std::string& units);

// How the kept trajectories of a study are stored (`ppsim mc --compression`, docs/output.md); every chunk
// carries its Fletcher32 checksum whichever it is.
// - None: the doubles as they are (little-endian). The default: the cheapest to write and to read back.
// - Rle: HDF5's shuffle, then deflate with zlib's run-length strategy (about 0.45 of None's size, bench/README.md).
// - Deflate: shuffle, then deflate at level 4 (the smallest, and the slowest).
enum class Compression { None, Rle, Deflate };
// "none", "rle", "deflate"; compressionFromName returns false for any other name.
const char* compressionName(Compression c);
bool compressionFromName(const std::string& name, Compression& out);

// The same dataset with its chunks made ahead of time, without any HDF5 call, so that any thread can
// do the work (the filters HDF5 would run: with Rle or Deflate a byte shuffle of the 8-byte elements,
// then zlib; always the Fletcher32 checksum), and one writer only stores the chunks (H5Dwrite_chunk). A
// reader cannot tell the two apart.
struct PackedDataset {
  std::string path;  // relative to the group it is written into: "bodies/payload/position"
  std::vector<hsize_t> dims, chunk;
  std::string units;
  Compression compression = Compression::Rle;
  std::vector<std::vector<hsize_t>> offsets;  // of each chunk, in elements
  std::vector<std::vector<unsigned char>> chunks;
  std::vector<std::uint32_t> masks;  // per chunk: 0, or 2 when deflate did not shrink it (stored shuffled only)
};
PackedDataset packCompressedDoubles(const std::string& path, const std::vector<hsize_t>& dims, const double* data,
                                    const std::string& units, Compression compression = Compression::Rle);
// The same of the columns cols[0 … dims[1]) (one column for a 1-D dataset) of the dims[0] rows of `stride`
// doubles at `rows` (a Trajectory's values): the chunks are filled from the rows, without an intermediate copy
// when they are stored uncompressed.
PackedDataset packColumns(const std::string& path, const std::vector<hsize_t>& dims, const double* rows, std::size_t stride,
                          const int* cols, const std::string& units, Compression compression);
// HDF5's Fletcher32 checksum of `len` bytes (H5_checksum_fletcher32, the value its filter stores).
std::uint32_t fletcher32(const unsigned char* data, std::size_t len);
// Creates the dataset (and the groups on its path) below `parent` and stores its chunks.
void writePacked(hid_t parent, const PackedDataset& p);
// The same into the group `at` that holds it, under `name` (the last part of p.path), the group already open.
void writePackedAt(hid_t at, const std::string& name, const PackedDataset& p);

// The properties of a study file (montecarlo/study_file.hpp): a metadata cache that never evicts, so a
// batch's metadata stays in memory until the flush that ends it; and a file-space strategy without
// free-space reuse, so a flushed state is never overwritten by later allocations.
Handle makeFileAccess();
Handle makeFileCreate();

// A file written atomically: created as path + ".partial", renamed to path by commit().
// Destroyed without commit(), the partial file is removed.
class AtomicFile {
 public:
  explicit AtomicFile(const std::string& path);
  ~AtomicFile();
  hid_t id() const { return file_.id(); }
  void commit();

 private:
  std::string path_, partial_;
  Handle file_;
  bool committed_ = false;
};

}  // namespace ppsim::h5
