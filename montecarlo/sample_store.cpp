#include "montecarlo/sample_store.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <utility>

#include "montecarlo/io/study_layout.hpp"

namespace ppsim {

namespace {

constexpr std::size_t kBlock = std::size_t{32} << 20;  // [bytes] mapped at a time

std::size_t elements(const std::vector<hsize_t>& dims) {
  std::size_t n = 1;
  for (hsize_t d : dims) n *= static_cast<std::size_t>(d);
  return n;
}

// Whether the chunks of `p` are the dataset's doubles as they are: uncompressed, rows of the full width, each
// chunk its rows' bytes then the 4-byte checksum, one after the other from row 0 (h5::packColumns' layout).
bool holdsDoubles(const h5::PackedDataset& p) {
  if constexpr (std::endian::native != std::endian::little) return false;
  if (p.compression != h5::Compression::None || p.dims.empty() || p.dims.size() > 2) return false;
  const std::size_t n = elements(p.dims);
  if (n == 0) return p.chunks.empty();
  const std::size_t width = p.dims.size() > 1 ? static_cast<std::size_t>(p.dims[1]) : 1;
  if (p.chunk.size() != p.dims.size() || (p.chunk.size() > 1 && p.chunk[1] != p.dims[1]) || p.chunk[0] == 0) return false;
  const std::size_t rows = static_cast<std::size_t>(p.chunk[0]), rows_total = static_cast<std::size_t>(p.dims[0]);
  if (p.chunks.size() != (rows_total + rows - 1) / rows || p.offsets.size() != p.chunks.size() ||
      p.masks.size() != p.chunks.size())
    return false;
  for (std::size_t c = 0; c < p.chunks.size(); ++c) {
    if (p.masks[c] != 0 || p.chunks[c].size() != rows * width * 8 + 4 || p.offsets[c].empty() || p.offsets[c][0] != c * rows)
      return false;
    for (std::size_t j = 1; j < p.offsets[c].size(); ++j)
      if (p.offsets[c][j] != 0) return false;
  }
  return true;
}

}  // namespace

SampleStore::~SampleStore() {
  for (const Block& b : blocks_) munmap(b.base, b.size);
}

double* SampleStore::allocate(std::size_t doubles) {
  const std::size_t bytes = (doubles * 8 + 63) / 64 * 64;
  if (bytes == 0) return nullptr;
  if (blocks_.empty() || blocks_.back().size - blocks_.back().used < bytes) {
    const std::size_t room = budget_ - mapped_;
    const std::size_t size = std::min(room, std::max(kBlock, (bytes + 4095) / 4096 * 4096));
    if (size < bytes) return nullptr;
    void* p = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) return nullptr;
#ifdef MADV_HUGEPAGE
    madvise(p, size, MADV_HUGEPAGE);  // a hint: fewer page faults where the kernel has huge pages
#endif
    blocks_.push_back({static_cast<unsigned char*>(p), size, 0});
    mapped_ += size;
  }
  Block& b = blocks_.back();
  auto* at = reinterpret_cast<double*>(b.base + b.used);
  b.used += bytes;
  used_ += bytes;
  return at;
}

bool SampleStore::isEnvelopeSignal(std::string_view name) {
  return name != layout::kTrajectoryTime && name != layout::kBodyQuaternion && name != layout::kParachuteReefStage &&
         name != layout::kParachutePhase;
}

namespace {

// Whether the store copies dataset `path` of a run: its time grid (the envelopes' lengths and grid) and its
// envelope signals.
bool copied(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return path == layout::kTrajectoryTime ||
         SampleStore::isEnvelopeSignal(slash == std::string::npos ? std::string_view(path)
                                                                  : std::string_view(path).substr(slash + 1));
}

}  // namespace

bool SampleStore::keep(std::size_t run, const std::vector<h5::PackedDataset>& packed) {
  runs_.erase(run);
  if (packed.empty()) return false;  // nothing kept (its group in the file is empty too)
  std::size_t doubles = 0;
  for (const h5::PackedDataset& p : packed) {
    if (!holdsDoubles(p)) return false;
    if (copied(p.path)) doubles += elements(p.dims);
  }
  // One allocation for the run (a run that does not fit leaves nothing behind).
  double* to = allocate(std::max<std::size_t>(doubles, 1));
  if (!to) return false;
  std::vector<Dataset> held;
  held.reserve(packed.size());
  for (const h5::PackedDataset& p : packed) {
    if (!copied(p.path)) continue;
    Dataset d{p.path, p.units, p.dims, to, elements(p.dims)};
    std::size_t left = d.size * 8;
    auto* bytes = reinterpret_cast<unsigned char*>(to);
    for (const auto& c : p.chunks) {
      const std::size_t n = std::min(left, c.size() - 4);
      std::memcpy(bytes, c.data(), n);
      bytes += n;
      left -= n;
    }
    to += d.size;
    held.push_back(std::move(d));
  }
  runs_.emplace(run, std::move(held));
  return true;
}

const std::vector<SampleStore::Dataset>* SampleStore::find(std::size_t run) const {
  const auto it = runs_.find(run);
  return it == runs_.end() ? nullptr : &it->second;
}

const SampleStore::Dataset* SampleStore::dataset(const std::vector<Dataset>& run, const std::string& path) {
  for (const Dataset& d : run)
    if (d.path == path) return &d;
  return nullptr;
}

}  // namespace ppsim
