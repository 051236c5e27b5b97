// The study file's vocabulary (montecarlo/io/study_layout.hpp): openStudy tells a study from anything else,
// the names agree with docs/output.md, and every name reaches the generated Python list.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <regex>
#include <set>
#include <sstream>

#include "core/config/config.hpp"
#include "core/errors.hpp"
#include "core/run.hpp"
#include "montecarlo/io/h5.hpp"
#include "montecarlo/io/run_output.hpp"
#include "montecarlo/io/study_layout.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/synthetic_study.hpp"

namespace ppsim {
namespace {

using test::tempPath;
using ::testing::AllOf;
using ::testing::HasSubstr;

const std::string kSrc = PPSIM_SOURCE_DIR;

std::string syntheticStudy(const std::string& name) {
  test::SyntheticStudy s;
  s.addEvent("taut", {0.5, 0.6, 0.7});
  const std::string path = tempPath(name);
  test::writeSyntheticStudy(path, s);
  return path;
}

// The HDF5 file of `ppsim run` on the small bungee model, written as the command writes it.
std::string runFile(const std::string& name) {
  const LoadedModel lm = loadModelFile(kSrc + "/tests/configs/mc/bungee_fast.toml");
  const RunOutcome res = simulate(lm);
  EXPECT_TRUE(res.ok) << res.reason;
  RunRecord rec;
  rec.wall_time = res.wall_time;
  rec.steps = res.steps;
  rec.key_times = res.key_times;
  const std::string path = tempPath(name);
  writeRunHdf5(path, lm, res.trajectory, rec);
  return path;
}

// H5_checksum_fletcher32 as HDF5 1.14 writes it, word by word (the rule h5::fletcher32 computes by blocks).
std::uint32_t fletcher32WordByWord(const unsigned char* d, std::size_t len) {
  std::uint32_t sum1 = 0, sum2 = 0;
  for (std::size_t words = len / 2; words > 0;) {
    std::size_t t = std::min<std::size_t>(words, 360);
    words -= t;
    for (; t > 0; --t, d += 2) {
      sum1 += (static_cast<std::uint32_t>(d[0]) << 8) | d[1];
      sum2 += sum1;
    }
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

TEST(PackedChunks, Fletcher32ByBlocksIsTheWordByWordSumToTheBit) {
  // Lengths around the 360-word block and odd ones, random bytes and all 0xff (the largest sums: 32-bit wrap
  // where it can happen).
  std::mt19937 g(3);
  for (std::size_t len : {0u, 1u, 2u, 3u, 719u, 720u, 721u, 722u, 1441u, 11864u, 35592u, 98304u, 98305u})
    for (int fill = 0; fill < 2; ++fill) {
      std::vector<unsigned char> b(len);
      for (unsigned char& c : b) c = fill ? 0xff : static_cast<unsigned char>(g());
      EXPECT_EQ(h5::fletcher32(b.data(), len), fletcher32WordByWord(b.data(), len)) << len << " bytes, fill " << fill;
    }
}

TEST(PackedChunks, ColumnsPackedFromTheRowsAreTheChunksOfTheGatheredArray) {
  // packColumns fills the chunks from a trajectory's rows; packCompressedDoubles of the same columns gathered
  // first is the reference, byte for byte (offsets, masks, checksums), for 1-D and [N, 3] datasets, a single
  // chunk and several (4096 rows a chunk: an edge chunk padded with zeros), and each compression.
  std::mt19937_64 g(5);
  const std::size_t stride = 7;
  for (std::size_t n : {0u, 1u, 1483u, 4096u, 9000u})
    for (h5::Compression c : {h5::Compression::None, h5::Compression::Rle, h5::Compression::Deflate})
      for (std::size_t width : {1u, 3u}) {
        std::vector<double> rows(n * stride);
        for (double& x : rows) x = static_cast<double>(g() >> 11) * 0x1.0p-40;
        const std::vector<int> cols = width == 1 ? std::vector<int>{5} : std::vector<int>{2, 6, 0};
        std::vector<double> gathered(n * width);
        for (std::size_t r = 0; r < n; ++r)
          for (std::size_t j = 0; j < width; ++j) gathered[r * width + j] = rows[r * stride + static_cast<std::size_t>(cols[j])];
        std::vector<hsize_t> dims{n};
        if (width > 1) dims.push_back(width);
        const h5::PackedDataset a = h5::packColumns("g/x", dims, rows.data(), stride, cols.data(), "m", c);
        const h5::PackedDataset b = h5::packCompressedDoubles("g/x", dims, gathered.data(), "m", c);
        EXPECT_EQ(a.dims, b.dims);
        EXPECT_EQ(a.chunk, b.chunk);
        EXPECT_EQ(a.offsets, b.offsets);
        EXPECT_EQ(a.masks, b.masks);
        EXPECT_EQ(a.chunks, b.chunks) << n << " rows, width " << width << ", " << h5::compressionName(c);
        EXPECT_EQ(a.units, b.units);
      }
}

TEST(OpenStudy, AStudyFileOpensReadOnlyAndReadWrite) {
  const std::string path = syntheticStudy("study.h5");
  for (StudyAccess access : {StudyAccess::ReadOnly, StudyAccess::ReadWrite}) {
    const h5::Handle f = openStudy(path, access);
    ASSERT_GE(f.id(), 0);
    EXPECT_EQ(h5::readU8(f.id(), layout::kStatusCode), (std::vector<std::uint8_t>{1, 1, 1}));
  }
  // Read-write: the handle writes.
  {
    const h5::Handle f = openStudy(path, StudyAccess::ReadWrite);
    const std::uint8_t failed = static_cast<std::uint8_t>(RunCode::Failed);
    h5::writeRows(f.id(), layout::kStatusCode, h5::Type::U8, 1, 1, &failed);
  }
  const h5::Handle f = openStudy(path, StudyAccess::ReadOnly);
  EXPECT_EQ(h5::readU8(f.id(), layout::kStatusCode), (std::vector<std::uint8_t>{1, 2, 1}));
}

TEST(OpenStudy, APpsimRunFileIsBadInputThatSaysWhatItIs) {
  const std::string path = runFile("run.h5");
  EXPECT_THAT([&] { (void)openStudy(path, StudyAccess::ReadOnly, " to merge"); },
              ThrowsMessage<ConfigError>(AllOf(HasSubstr(path + ": expected a study file (made by ppsim mc) to merge, found "),
                                               HasSubstr("the output of ppsim run (one run"),
                                               HasSubstr("no /meta kind = \"dispersion study\""))));
}

TEST(OpenStudy, ANonHdf5FileIsBadInput) {
  const std::string path = tempPath("text.h5");
  test::writeText(path, "drop_id,event,time_s\n1,taut,0.5\n");
  EXPECT_THAT(
      [&] { (void)openStudy(path, StudyAccess::ReadOnly); },
      ThrowsMessage<ConfigError>(HasSubstr(path + ": expected a study file (made by ppsim mc), found a file HDF5 cannot open")));
  EXPECT_THAT([&] { (void)openStudy(tempPath("none.h5"), StudyAccess::ReadWrite); },
              ThrowsMessage<ConfigError>(HasSubstr("found no such file")));
  EXPECT_THAT([&] { (void)openStudy(::testing::TempDir(), StudyAccess::ReadOnly); },
              ThrowsMessage<ConfigError>(HasSubstr("found a directory")));
}

TEST(OpenStudy, AStudyLackingADatasetNamesIt) {
  const std::string path = syntheticStudy("damaged.h5");
  {
    h5::Handle f(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    ASSERT_GE(f.id(), 0);
    h5::removeLink(f.id(), layout::kKeyTimeTime);
  }
  EXPECT_THAT([&] { (void)openStudy(path, StudyAccess::ReadOnly); },
              ThrowsMessage<ConfigError>(HasSubstr("found a damaged study without /keytimes/time")));
}

// Issue 14: the per-run tables must agree with /status/code (one row per run) and with their name lists
// (a /keytimes/time of 5 rows in a 20-run file was accepted).
TEST(OpenStudy, PerRunTablesOfTheWrongShapeAreADamagedStudy) {
  const auto damaged = [](const char* path, std::vector<hsize_t> dims) {
    const std::string file = syntheticStudy("shape.h5");  // 3 runs, 1 event
    {
      h5::Handle f(H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
      h5::removeLink(f.id(), path);
      std::vector<double> zeros(static_cast<std::size_t>(dims[0] * (dims.size() > 1 ? dims[1] : 1)), 0.0);
      h5::writeDoubles(f.id(), path, dims, zeros.data(), "s");
    }
    return file;
  };
  const std::string rows = damaged(layout::kKeyTimeTime, {2, 1});
  EXPECT_THAT([&] { (void)openStudy(rows, StudyAccess::ReadOnly); },
              ThrowsMessage<ConfigError>(
                  HasSubstr("found a damaged study: /keytimes/time has 2 rows, expected 3 (one per run, as /status/code)")));
  const std::string cols = damaged(layout::kKeyTimeTime, {3, 4});
  EXPECT_THAT([&] { (void)openStudy(cols, StudyAccess::ReadOnly); },
              ThrowsMessage<ConfigError>(
                  HasSubstr("found a damaged study: /keytimes/time has 4 columns, expected as many as /keytimes/names names")));
  const std::string vec = damaged(layout::kInputValues, {3});
  EXPECT_THAT([&] { (void)openStudy(vec, StudyAccess::ReadOnly); },
              ThrowsMessage<ConfigError>(HasSubstr("found a damaged study: /inputs/values has 3 rows (not a table)")));
}

// The on-disk names, deliberately as literals: the layout of docs/output.md.
TEST(StudyLayout, NamesAreThoseOfDocsOutputMd) {
  EXPECT_STREQ(layout::kStatusCode, "status/code");
  EXPECT_STREQ(layout::kKeyTimeTime, "keytimes/time");
  EXPECT_STREQ(layout::kMetaComplete, "complete");
  EXPECT_STREQ(layout::kStudyKind, "dispersion study");
  EXPECT_EQ(static_cast<int>(RunCode::NotRun), 0);
  EXPECT_EQ(static_cast<int>(RunCode::Ok), 1);
  EXPECT_EQ(static_cast<int>(RunCode::Failed), 2);
  // Every dataset path of the layout (a name with a '/' in it) is in the docs' listing of the study file.
  std::stringstream doc;
  doc << std::ifstream(kSrc + "/docs/output.md").rdbuf();
  const std::string text = doc.str();
  const std::string& listing = text;  // the listings of `ppsim run` and of `ppsim mc`
  std::size_t paths = 0;
  for (const layout::Name& n : layout::allNames()) {
    const std::string v = n.value;
    if (v.find('/') == std::string::npos || v.find(' ') != std::string::npos) continue;
    ++paths;
    const std::string path = v.substr(0, v.find('/')), leaf = v.substr(v.find('/') + 1);
    // "/status/code", or a row that lists several leaves of one group ("/phases/start, end").
    const bool listed = listing.find("/" + v) != std::string::npos ||
                        std::regex_search(listing, std::regex("/" + path + "/[a-z_, ]*\\b" + leaf + "\\b"));
    EXPECT_TRUE(listed) << n.identifier << " = \"" << v << "\" is not in docs/output.md";
  }
  EXPECT_GT(paths, 30u);
}

// allNames() lists every constant of the header, so the generated layout.py has them all.
TEST(StudyLayout, AllNamesListsEveryConstantOfTheHeader) {
  std::stringstream hpp;
  hpp << std::ifstream(kSrc + "/montecarlo/io/study_layout.hpp").rdbuf();
  const std::string text = hpp.str();
  std::set<std::string> declared, listed;
  const std::regex decl(R"(inline constexpr char (k[A-Za-z0-9]+)\[\])");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), decl); it != std::sregex_iterator(); ++it)
    declared.insert((*it)[1]);
  for (const layout::Name& n : layout::allNames()) EXPECT_TRUE(listed.insert(n.identifier).second) << n.identifier << " twice";
  EXPECT_GT(declared.size(), 100u);
  EXPECT_EQ(declared, listed);
}

}  // namespace
}  // namespace ppsim
