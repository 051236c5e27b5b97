// Writes analysis/report/ppsim_report/layout.py, the report's copy of the study file's vocabulary, from
// montecarlo/io/study_layout.hpp: every name as a Python constant (kStatusCode -> STATUS_CODE), the run
// codes (RunCode::Ok -> RUN_OK) and the datasets every study holds. The generated file is committed; the
// ctest Layout.PythonIsGenerated regenerates it and fails when the committed copy differs.
//
//   build/bin/write_layout_py analysis/report/ppsim_report/layout.py      (no argument: standard output)
#include <cctype>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <utility>

#include "montecarlo/io/study_layout.hpp"

namespace {

// kStatusWallTime -> STATUS_WALL_TIME; kLo3Sigma -> LO3_SIGMA; NotRun -> NOT_RUN.
std::string pythonName(const std::string& identifier) {
  const std::string s = identifier.size() > 1 && identifier[0] == 'k' && std::isupper(static_cast<unsigned char>(identifier[1]))
                            ? identifier.substr(1)
                            : identifier;
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (i > 0 && std::isupper(c)) out += '_';
    out += static_cast<char>(std::toupper(c));
  }
  return out;
}

std::string pythonString(const std::string& v) {
  std::string out = "\"";
  for (char c : v) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string layoutPy() {
  using namespace ppsim::layout;
  std::ostringstream os;
  os << "\"\"\"The study file's vocabulary (docs/output.md), generated from montecarlo/io/study_layout.hpp by\n"
     << "montecarlo/io/write_layout_py: do not edit. Regenerate with\n"
     << "    build/bin/write_layout_py analysis/report/ppsim_report/layout.py\n"
     << "(the ctest Layout.PythonIsGenerated fails when this file differs from what the C++ names give).\n"
     << "Paths are from the file's root unless study_layout.hpp says they are relative to a group.\"\"\"\n\n"
     << "# /status/code values (RunCode)\n";
  for (const Code& c : runCodes()) os << "RUN_" << pythonName(c.identifier) << " = " << static_cast<int>(c.value) << "\n";
  os << "\n# Names\n";
  for (const Name& n : allNames()) os << pythonName(n.identifier) << " = " << pythonString(n.value) << "\n";
  os << "\n# What makes an HDF5 file a study: /meta kind = STUDY_KIND and these datasets\n"
     << "STUDY_DATASETS = (";
  const char* sep = "";
  for (const char* d : studyDatasets()) os << std::exchange(sep, ", ") << pythonString(d);
  os << ")\n";
  return os.str();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 2) {
    std::fprintf(stderr, "usage: write_layout_py [OUT.py]\n");
    return 2;
  }
  const std::string text = layoutPy();
  if (argc == 1) {
    std::cout << text;
    return std::cout ? 0 : 1;
  }
  std::ofstream out(argv[1], std::ios::binary | std::ios::trunc);
  out << text;
  out.flush();
  if (!out) {
    std::fprintf(stderr, "write_layout_py: cannot write %s\n", argv[1]);
    return 1;
  }
  return 0;
}
