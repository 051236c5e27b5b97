// Test helpers for study files: walk every dataset, compare two files bit for bit, or the runs one holds with
// the same runs of another.
#pragma once
#include <gtest/gtest.h>

#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "montecarlo/io/h5.hpp"

namespace ppsim::test {

// Every dataset path below `prefix` ("" for the root), depth first, in name order.
inline void listDatasets(hid_t file, const std::string& prefix, std::vector<std::string>& out) {
  for (const std::string& name : h5::listGroup(file, prefix.empty() ? "/" : prefix)) {
    const std::string path = prefix + "/" + name;
    if (h5::isGroup(file, path))
      listDatasets(file, path, out);
    else
      out.push_back(path);
  }
}

// The raw bytes of a dataset (strings as their text, joined by '\0').
inline std::vector<char> datasetBytes(hid_t file, const std::string& path) {
  h5::Handle d = h5::openDataset(file, path);
  h5::Handle type(H5Dget_type(d.id()), H5Tclose);
  if (H5Tget_class(type.id()) == H5T_STRING) {
    std::vector<char> out;
    for (const std::string& s : h5::readStrings(file, path)) {
      out.insert(out.end(), s.begin(), s.end());
      out.push_back('\0');
    }
    return out;
  }
  h5::Handle mem(H5Tget_native_type(type.id(), H5T_DIR_DEFAULT), H5Tclose);
  h5::Handle space(H5Dget_space(d.id()), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.id());
  std::vector<char> out(static_cast<std::size_t>(n) * H5Tget_size(mem.id()));
  if (n > 0) H5Dread(d.id(), mem.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  return out;
}

struct OpenFile {
  h5::Handle f;
  explicit OpenFile(const std::string& path) : f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose) {}
  hid_t id() const { return f.id(); }
};

// The two files hold the same datasets with the same bytes, except those `skip` accepts (wall times).
inline ::testing::AssertionResult sameStudies(const std::string& a, const std::string& b,
                                              const std::function<bool(const std::string&)>& skip) {
  OpenFile fa(a), fb(b);
  if (fa.id() < 0 || fb.id() < 0) return ::testing::AssertionFailure() << "cannot open " << (fa.id() < 0 ? a : b);
  std::vector<std::string> da, db;
  listDatasets(fa.id(), "", da);
  listDatasets(fb.id(), "", db);
  if (da != db) return ::testing::AssertionFailure() << "different datasets: " << da.size() << " vs " << db.size();
  std::size_t compared = 0;
  for (const std::string& p : da) {
    if (skip(p)) continue;
    if (datasetBytes(fa.id(), p) != datasetBytes(fb.id(), p)) return ::testing::AssertionFailure() << p << " differs";
    ++compared;
  }
  return ::testing::AssertionSuccess() << compared << " datasets equal";
}

inline bool isWallTime(const std::string& p) { return p == "/status/wall_time"; }

// The runs /status/code of the study marks done.
inline std::size_t doneRuns(const std::string& path) {
  OpenFile f(path);
  std::size_t n = 0;
  for (std::uint8_t c : h5::readU8(f.id(), "status/code")) n += c != 0;
  return n;
}

// Every run that `part` (a study stopped part-way) marks done has the outputs of that run in `whole`.
inline ::testing::AssertionResult doneRowsEqual(const std::string& part, const std::string& whole) {
  OpenFile a(part), b(whole);
  const auto code = h5::readU8(a.id(), "status/code");
  std::vector<hsize_t> dims;
  const auto va = h5::readDoubles(a.id(), "outputs/values", &dims), vb = h5::readDoubles(b.id(), "outputs/values");
  std::size_t compared = 0;
  for (std::size_t i = 0; i < code.size(); ++i) {
    if (code[i] == 0) continue;
    for (std::size_t k = 0; k < dims[1]; ++k)
      if (va[i * dims[1] + k] != vb[i * dims[1] + k])
        return ::testing::AssertionFailure() << "run " << i << ", output " << k << ": " << va[i * dims[1] + k] << " in " << part
                                             << ", " << vb[i * dims[1] + k] << " in " << whole;
    ++compared;
  }
  return ::testing::AssertionSuccess() << compared << " done runs equal";
}

}  // namespace ppsim::test
