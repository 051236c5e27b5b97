#include "montecarlo/run_codec.hpp"

namespace ppsim::codec {

void Writer::append(const void* data, std::size_t n) {
  if (n == 0) return;
  const std::size_t at = bytes_.size();
  bytes_.resize(at + n);
  std::memcpy(bytes_.data() + at, data, n);
}

void Writer::putString(const std::string& s) {
  put<std::uint64_t>(s.size());
  append(s.data(), s.size());
}

std::string Reader::getString() {
  const auto n = get<std::uint64_t>();
  if (n > static_cast<std::uint64_t>(end_ - p_)) throw std::runtime_error("run codec: a string runs past the end");
  std::string s(reinterpret_cast<const char*>(p_), static_cast<std::size_t>(n));
  p_ += n;
  return s;
}

namespace {
void putVec3(Writer& w, const Vector3d& v) {
  for (int j = 0; j < 3; ++j) w.put<double>(v[j]);
}
Vector3d getVec3(Reader& r) {
  Vector3d v;
  for (int j = 0; j < 3; ++j) v[j] = r.get<double>();
  return v;
}
}  // namespace

void putRun(Writer& w, const RunResult& r) {
  w.put<std::uint64_t>(r.index);
  w.put<std::uint8_t>(r.ok ? 1 : 0);
  w.putString(r.reason);
  w.put<double>(r.wall_time);
  w.put<double>(r.end_time);
  w.put<std::int64_t>(r.steps);
  w.put<std::int64_t>(r.rhs_evaluations);
  w.put<std::int64_t>(r.other_evaluations);
  w.put<std::uint64_t>(r.stream);
  w.put<std::uint64_t>(r.key_times.size());
  for (const KeyTime& k : r.key_times) {
    w.putString(k.name);
    w.put<double>(k.time);
    w.put<std::int32_t>(k.body);
    putVec3(w, k.position);
    putVec3(w, k.velocity);
  }
  w.putVector(r.outputs);
  w.put<std::uint8_t>(r.has_trajectory ? 1 : 0);
  w.put<std::uint64_t>(r.packed.size());
  for (const h5::PackedDataset& p : r.packed) {
    w.putString(p.path);
    w.putVector(p.dims);
    w.putVector(p.chunk);
    w.putString(p.units);
    w.put<std::uint8_t>(static_cast<std::uint8_t>(p.compression));
    w.put<std::uint64_t>(p.offsets.size());
    for (const auto& o : p.offsets) w.putVector(o);
    w.put<std::uint64_t>(p.chunks.size());
    for (const auto& c : p.chunks) w.putVector(c);
    w.putVector(p.masks);
  }
}

RunResult getRun(Reader& r) {
  RunResult out;
  out.index = static_cast<std::size_t>(r.get<std::uint64_t>());
  out.ok = r.get<std::uint8_t>() != 0;
  out.reason = r.getString();
  out.wall_time = r.get<double>();
  out.end_time = r.get<double>();
  out.steps = static_cast<long>(r.get<std::int64_t>());
  out.rhs_evaluations = static_cast<long>(r.get<std::int64_t>());
  out.other_evaluations = static_cast<long>(r.get<std::int64_t>());
  out.stream = r.get<std::uint64_t>();
  const auto nk = r.get<std::uint64_t>();
  for (std::uint64_t k = 0; k < nk; ++k) {
    KeyTime kt;
    kt.name = r.getString();
    kt.time = r.get<double>();
    kt.body = r.get<std::int32_t>();
    kt.position = getVec3(r);
    kt.velocity = getVec3(r);
    out.key_times.push_back(std::move(kt));
  }
  out.outputs = r.getVector<double>();
  out.has_trajectory = r.get<std::uint8_t>() != 0;
  const auto np = r.get<std::uint64_t>();
  for (std::uint64_t k = 0; k < np; ++k) {
    h5::PackedDataset p;
    p.path = r.getString();
    p.dims = r.getVector<hsize_t>();
    p.chunk = r.getVector<hsize_t>();
    p.units = r.getString();
    const auto compression = r.get<std::uint8_t>();
    if (compression > static_cast<std::uint8_t>(h5::Compression::Deflate))
      throw std::runtime_error("run codec: a packed dataset with an unknown compression " + std::to_string(compression));
    p.compression = static_cast<h5::Compression>(compression);
    const auto no = r.get<std::uint64_t>();
    for (std::uint64_t j = 0; j < no; ++j) p.offsets.push_back(r.getVector<hsize_t>());
    const auto nc = r.get<std::uint64_t>();
    for (std::uint64_t j = 0; j < nc; ++j) p.chunks.push_back(r.getVector<unsigned char>());
    p.masks = r.getVector<std::uint32_t>();
    out.packed.push_back(std::move(p));
  }
  return out;
}

}  // namespace ppsim::codec
