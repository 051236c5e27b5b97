// Plain-text tables of the CLI: padding that counts UTF-8 characters, so columns headed "±3σ" line up.
#pragma once
#include <string>

namespace ppsim::cli {

// s padded with blanks to `width` characters (code points), on the left when `right` (right-aligned).
inline std::string pad(const std::string& s, std::size_t width, bool right = false) {
  std::size_t chars = 0;
  for (unsigned char c : s) chars += (c & 0xC0) != 0x80;
  const std::string fill(chars < width ? width - chars : 0, ' ');
  return right ? fill + s : s + fill;
}

// The line without its trailing blanks.
inline std::string rstrip(std::string s) {
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

}  // namespace ppsim::cli
