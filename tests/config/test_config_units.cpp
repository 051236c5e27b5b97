// core/config_units: the unit of every numeric config key agrees with the unit column of docs/config.md,
// so that every HDF5 dataset of a dispersed parameter carries the unit the documentation promises.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>

#include "core/config/config.hpp"
#include "core/config/units.hpp"

using namespace ppsim;

namespace {

// The docs' unit column in the ASCII spelling of the HDF5 attributes: ² → ^2, ³ → ^3, — → "" (no number).
std::string ascii(std::string u) {
  const std::pair<const char*, const char*> subs[] = {{"²", "^2"}, {"³", "^3"}, {"—", ""}};
  for (const auto& [from, to] : subs)
    for (std::size_t p; (p = u.find(from)) != std::string::npos;) u.replace(p, std::string(from).size(), to);
  return u;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(' '), b = s.find_last_not_of(' ');
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

// key → unit cell, from every table row of docs/config.md whose first cell names keys in backticks.
std::map<std::string, std::string> documentedUnits() {
  std::ifstream in(std::string(PPSIM_SOURCE_DIR) + "/docs/config.md");
  std::map<std::string, std::string> out;
  for (std::string l; std::getline(in, l);) {
    if (l.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(l.substr(1));
    for (std::string c; std::getline(ss, c, '|');) cells.push_back(trim(c));
    if (cells.size() < 4) continue;
    const std::string& keys = cells[0];
    for (std::size_t a = keys.find('`'); a != std::string::npos; a = keys.find('`', keys.find('`', a + 1) + 1))
      out[keys.substr(a + 1, keys.find('`', a + 1) - a - 1)] = ascii(cells[2]);
  }
  return out;
}

}  // namespace

TEST(ConfigUnits, EveryKeyHasTheUnitDocsConfigMdGivesIt) {
  const auto docs = documentedUnits();
  for (const std::string& key : configKeys()) {
    const auto it = docs.find(key);
    ASSERT_NE(it, docs.end()) << key;
    // Component-dependent units are checked below; here their description must match the docs' wording.
    if (key == "virtual_body.q" || key == "virtual_body.qdot") continue;
    EXPECT_EQ(findConfigUnit(key), it->second) << key << ": add its unit to core/config_units.cpp";
  }
}

TEST(ConfigUnits, ComponentsOfMixedKeys) {
  EXPECT_EQ(findConfigUnit("environment.wind.profile", 0), "m");
  EXPECT_EQ(findConfigUnit("environment.wind.profile", 2), "m/s");
  EXPECT_EQ(findConfigUnit("virtual_body.q", 0, "cable"), "deg");
  EXPECT_EQ(findConfigUnit("virtual_body.q", 1, "cable"), "m");
  EXPECT_EQ(findConfigUnit("virtual_body.qdot", 1, "cable"), "m/s");
  EXPECT_EQ(findConfigUnit("virtual_body.q", 2, "euler"), "deg");
  EXPECT_EQ(findConfigUnit("virtual_body.qdot", 0, "cartesian"), "m/s");
  EXPECT_EQ(findConfigUnit("virtual_body.q"), "deg or m per component");  // the docs' wording
  EXPECT_EQ(findConfigUnit("body.name"), "");
  EXPECT_EQ(findConfigUnit("no.such.key"), "");
}
