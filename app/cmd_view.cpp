// `ppsim view RUN.h5 -o drop.html` and `ppsim view STUDY.h5 --run 17 -o drop.html`: one run in 3-D in a browser,
// one self-contained HTML file (docs/view.md; the data and the page: analysis/view_data.hpp, view_page.hpp).
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "analysis/view_page.hpp"
#include "app/commands.hpp"
#include "app/option_checks.hpp"

namespace ppsim::cli {

namespace {

struct ViewArgs {
  std::string in, out;
  std::uint64_t run = 0;
  bool quiet = false;
};

int runView(const ViewArgs& a, bool run_given) {
  const analysis::ViewWritten w = analysis::writeView(a.in, run_given ? std::optional<std::size_t>(a.run) : std::nullopt, a.out);
  if (!a.quiet) {
    std::printf("ppsim view %s -> %s\n", a.in.c_str(), a.out.c_str());
    std::printf("  %zu samples over %.6g s; %zu bytes (%zu of them data and page, %.0f bytes per simulated second)\n", w.samples,
                w.duration, w.bytes, w.data_bytes, w.duration > 0 ? static_cast<double>(w.data_bytes) / w.duration : 0.0);
    for (const std::string& n : w.notes) std::printf("  note: %s\n", n.c_str());
  }
  return 0;
}

}  // namespace

Command addViewCommand(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* sub = app.add_subcommand("view", "Write a self-contained HTML page that shows one run in 3-D (docs/view.md)");
  sub->add_option("file", a->in, "A run file (ppsim run --out) or a study file (ppsim mc)")->required();
  sub->add_option("-o,--out", a->out, "The HTML file to write (replaced atomically)")->required();
  CLI::Option* run = sub->add_option("--run", a->run, "The run of a study to show (one with a kept trajectory; default 0)")
                         ->transform(integerIn(0, kMaxRuns - 1, "a run index"));
  sub->add_flag("-q,--quiet", a->quiet, "Print nothing on success");
  sub->footer(
      "three.js is inlined from Debian's libjs-three (/usr/share/javascript/three/three.min.js; override: PPSIM_THREE_JS).\n"
      "Exit codes: 0 written, 2 bad input (not a ppsim file, a run not kept, three.js missing), 1 other errors.");
  return {sub, [a, run] { return runView(*a, run->count() > 0); }};
}

}  // namespace ppsim::cli
