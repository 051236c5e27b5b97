// The bytes of a finished run (montecarlo/study.hpp RunResult) as one MPI rank sends it to the writer
// (montecarlo/mpi_driver.cpp): every field the study file stores, doubles bit for bit, the kept
// trajectory as its compressed chunks. Host byte order (the ranks of one job share an architecture).
// A decoder that finds the bytes malformed (short, or a count that runs past the end) throws
// std::runtime_error.
#pragma once
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "montecarlo/study.hpp"

namespace ppsim::codec {

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    append(&v, sizeof(T));
  }
  void putString(const std::string& s);
  template <class T>
  void putVector(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    put<std::uint64_t>(v.size());
    append(v.data(), v.size() * sizeof(T));
  }
  std::vector<unsigned char>& bytes() { return bytes_; }

 private:
  void append(const void* data, std::size_t n);  // out of line: GCC 12 misreads an inlined insert (-Wstringop-overflow)
  std::vector<unsigned char> bytes_;
};

class Reader {
 public:
  Reader(const unsigned char* data, std::size_t size) : p_(data), end_(data + size) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    T v;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  std::string getString();
  template <class T>
  std::vector<T> getVector() {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto n = get<std::uint64_t>();
    if (n > static_cast<std::uint64_t>(end_ - p_) / sizeof(T)) throw std::runtime_error("run codec: a count runs past the end");
    std::vector<T> v(static_cast<std::size_t>(n));
    if (n > 0) std::memcpy(v.data(), p_, static_cast<std::size_t>(n) * sizeof(T));
    p_ += n * sizeof(T);
    return v;
  }
  bool atEnd() const { return p_ == end_; }

 private:
  void need(std::size_t n) const {
    if (static_cast<std::size_t>(end_ - p_) < n) throw std::runtime_error("run codec: the message ends early");
  }
  const unsigned char* p_;
  const unsigned char* end_;
};

// A run as the study file needs it: index, ok, reason, wall and end times, steps, stream, key times (name,
// time, body, position, velocity), outputs and the packed trajectory. (A replay's full trajectory and
// model are not sent: a study run never has them.)
void putRun(Writer& w, const RunResult& r);
RunResult getRun(Reader& r);

}  // namespace ppsim::codec
