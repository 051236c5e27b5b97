#include "montecarlo/sample_store.hpp"

#include <bit>
#include <cstring>
#include <mutex>
#include <utility>

namespace ppsim {

namespace {

std::mutex g_attached_mutex;
std::vector<std::pair<hid_t, const SampleStore*>> g_attached;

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

bool SampleStore::keep(std::size_t run, std::vector<h5::PackedDataset>& packed) {
  if (auto it = runs_.find(run); it != runs_.end()) {
    bytes_ -= it->second.second;
    runs_.erase(it);
  }
  std::size_t bytes = 0;
  for (const h5::PackedDataset& p : packed) {
    if (!holdsDoubles(p)) return false;
    bytes += sizeof(h5::PackedDataset) + p.path.size() + p.units.size();
    for (const auto& c : p.chunks) bytes += c.size() + sizeof(c);
  }
  if (bytes > budget_ || bytes_ + bytes > budget_) return false;
  bytes_ += bytes;
  runs_.emplace(run, std::make_pair(std::move(packed), bytes));
  packed.clear();
  return true;
}

const std::vector<h5::PackedDataset>* SampleStore::find(std::size_t run) const {
  const auto it = runs_.find(run);
  return it == runs_.end() ? nullptr : &it->second.first;
}

const h5::PackedDataset* SampleStore::dataset(const std::vector<h5::PackedDataset>& run, const std::string& path) {
  for (const h5::PackedDataset& p : run)
    if (p.path == path) return &p;
  return nullptr;
}

void copyStoredValues(const h5::PackedDataset& p, double* out) {
  std::size_t left = elements(p.dims) * 8;
  auto* to = reinterpret_cast<unsigned char*>(out);
  for (const auto& c : p.chunks) {
    const std::size_t n = std::min(left, c.size() - 4);
    std::memcpy(to, c.data(), n);
    to += n;
    left -= n;
  }
}

const SampleStore* SampleStore::attachedTo(hid_t file) {
  std::lock_guard<std::mutex> lock(g_attached_mutex);
  for (const auto& [f, s] : g_attached)
    if (f == file) return s;
  return nullptr;
}

SampleStore::Attach::Attach(hid_t file, const SampleStore* store) : file_(file) {
  std::lock_guard<std::mutex> lock(g_attached_mutex);
  g_attached.emplace_back(file, store);
}

SampleStore::Attach::~Attach() {
  std::lock_guard<std::mutex> lock(g_attached_mutex);
  for (auto it = g_attached.begin(); it != g_attached.end(); ++it)
    if (it->first == file_) {
      g_attached.erase(it);
      break;
    }
}

}  // namespace ppsim
