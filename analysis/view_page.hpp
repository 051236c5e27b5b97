// The page of `ppsim view` (docs/view.md): one self-contained HTML file, three.js (Debian's libjs-three) and the
// run's data (analysis/view_data.hpp) inlined into the template analysis/view/page.html, written atomically.
#pragma once
#include <string>
#include <vector>

#include "analysis/view_data.hpp"

namespace ppsim::analysis {

// Where three.js is looked for, in order: $PPSIM_THREE_JS alone when it is set, else Debian's libjs-three
// (/usr/share/javascript/three/three.min.js) and the same under /usr/local.
std::vector<std::string> threeJsCandidates();
// The text of the first candidate that is a readable file. None: ConfigError naming every path looked in.
std::string readThreeJs();

// The page: the template with `three_js` and the encoded data inlined.
std::string makeViewPage(const ViewData& v, const std::string& three_js);

// readViewData → readThreeJs → makeViewPage → writeTextAtomically (analysis/check.hpp: path.partial, then renamed); returns the
// page's size [bytes] and the number of samples shown.
struct ViewWritten {
  std::size_t bytes = 0, samples = 0, data_bytes = 0;
  double duration = 0.0;  // [s] of simulated time
  std::vector<std::string> notes;
};
ViewWritten writeView(const std::string& in, std::optional<std::size_t> run, const std::string& out);

}  // namespace ppsim::analysis
