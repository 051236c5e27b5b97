#include "analysis/view_page.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "analysis/check.hpp"  // writeTextAtomically
#include "core/errors.hpp"

namespace ppsim::analysis {

extern const char* const kViewPageTemplate;  // analysis/view/page.html, embedded at build time (view_page_template.cpp)

namespace {

// Replaces the one occurrence of `marker` in `page` with `text`.
void fill(std::string& page, const std::string& marker, const std::string& text) {
  const std::size_t at = page.find(marker);
  if (at == std::string::npos) throw std::logic_error("the view template has no " + marker);
  page.replace(at, marker.size(), text);
}

std::string escapeHtml(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace

std::vector<std::string> threeJsCandidates() {
  const char* env = std::getenv("PPSIM_THREE_JS");
  if (env && *env) return {env};
  return {"/usr/share/javascript/three/three.min.js", "/usr/local/share/javascript/three/three.min.js"};
}

std::string readThreeJs() {
  const std::vector<std::string> paths = threeJsCandidates();
  std::string looked;
  for (const std::string& p : paths) {
    std::ifstream in(p, std::ios::binary);
    if (in) {
      std::ostringstream s;
      s << in.rdbuf();
      const std::string text = s.str();
      // Inside <script>, "</script" would end the element early.
      if (text.find("</script") != std::string::npos)
        throw ConfigError(p + ": expected three.js (a script that can be inlined), found a file holding \"</script\"");
      return text;
    }
    looked += (looked.empty() ? "" : ", ") + p + " (" + std::strerror(errno) + ")";
  }
  throw ConfigError("three.js not found: looked in " + looked +
                    "; install Debian's libjs-three (scripts/setup does) or set PPSIM_THREE_JS to a three.min.js (r111 or "
                    "later, the classic build that defines THREE)");
}

std::string makeViewPage(const ViewData& v, const std::string& three_js) {
  const ViewEncoding enc = encodeViewData(v);
  std::string page = kViewPageTemplate;
  std::string title = v.source + (v.kind == "study" ? " run " + std::to_string(v.run) : "");
  fill(page, "@@TITLE@@", escapeHtml(title));
  fill(page, "@@THREE_JS@@", three_js);
  fill(page, "@@MANIFEST@@", enc.manifest);
  fill(page, "@@DATA@@", encodeBase64(enc.blob));
  return page;
}

ViewWritten writeView(const std::string& in, std::optional<std::size_t> run, const std::string& out) {
  const ViewData v = readViewData(in, run);
  const std::string three = readThreeJs();
  const std::string page = makeViewPage(v, three);
  writeTextAtomically(out, page);
  ViewWritten w;
  w.bytes = page.size();
  w.data_bytes = page.size() - three.size();
  w.samples = v.t.size();
  w.duration = v.t.back() - v.t.front();
  w.notes = v.notes;
  return w;
}

}  // namespace ppsim::analysis
