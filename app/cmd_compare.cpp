// `ppsim compare STUDY TESTS [--strict]`: the study's envelope of each key time and phase duration against
// drop-test values, printed as a table and stored in the study under /comparison (docs/compare_check.md).
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>

#include "analysis/compare.hpp"
#include "app/commands.hpp"
#include "app/table_text.hpp"
#include "montecarlo/io/run_output.hpp"

namespace {

using namespace ppsim;
using ppsim::cli::pad;

void printIllustrative(const std::string& tests) {
  std::printf("  ############################################################################################\n");
  std::printf("  ## ILLUSTRATIVE TEST DATA, NOT MEASUREMENTS: %s says so in its header.\n", tests.c_str());
  std::printf("  ## Agreement or disagreement with these values says nothing about the model's validity.\n");
  std::printf("  ############################################################################################\n");
}

const char* inOut(bool in) { return in ? "in" : "OUT"; }

std::string zText(double z) {
  char buf[32];
  std::snprintf(buf, sizeof buf, std::abs(z) < 1e4 || !std::isfinite(z) ? "%+.2f" : "%+.2e", z);
  return buf;
}

void printComparison(const analysis::StudyView& sv, const analysis::TestData& td, const analysis::Comparison& c) {
  std::printf("ppsim compare %s %s\n", sv.info.path.c_str(), td.path.c_str());
  if (c.illustrative) printIllustrative(td.path);
  std::printf("  study: %zu runs, %zu ok%s%s; test data: %zu drops, %zu values\n", sv.info.runs, sv.info.ok,
              sv.info.config_path.empty() ? "" : ", config ", sv.info.config_path.c_str(), td.drops.size(), td.values.size());
  for (const std::string& w : c.warnings) std::printf("  warning: %s\n", w.c_str());
  std::printf(
      "  Envelopes over the ok runs: mean ± 3σ, the 0.135–99.865 %% quantiles, min–max (closed intervals).\n"
      "  z = (value − mean)/σ; percentile = 100·(#runs below + ½·#runs equal)/n. Values outside are marked OUT.\n");
  for (std::size_t qi = 0; qi < c.quantities.size(); ++qi) {
    const analysis::ComparedQuantity& q = c.quantities[qi];
    const analysis::ScalarEnvelope& e = q.envelope;
    const char* u = q.unit.c_str();
    std::printf("\n  %s [%s]: n = %zu (of %zu ok runs), mean %.4f, σ %.4f\n", q.label.c_str(), u, e.n, sv.info.ok, e.mean, e.std);
    std::printf("    ±3σ [%.4f, %.4f]   quantiles [%.4f, %.4f]   min–max [%.4f, %.4f]\n", e.lo_3sigma, e.hi_3sigma, e.q_lo,
                e.q_hi, e.min, e.max);
    std::printf("    %s %s %s %s   %s %s %s\n", pad("drop", 12).c_str(), pad("value", 12, true).c_str(),
                pad("z", 9, true).c_str(), pad("percentile", 12, true).c_str(), pad("±3σ", 5).c_str(),
                pad("quantiles", 9).c_str(), pad("min–max", 7).c_str());
    for (const analysis::ComparisonRow& r : c.rows) {
      if (r.quantity != qi) continue;
      const bool all_in = r.inside_3sigma && r.inside_quantiles && r.inside_minmax;
      char value[32], pct[32];
      std::snprintf(value, sizeof value, "%.4f", r.test_value);
      std::snprintf(pct, sizeof pct, "%.1f %%", r.percentile);
      const std::string line = "    " + pad(r.drop_id, 12) + " " + pad(value, 12, true) + " " + pad(zText(r.z), 9, true) + " " +
                               pad(pct, 12, true) + "   " + pad(inOut(r.inside_3sigma), 5) + " " +
                               pad(inOut(r.inside_quantiles), 9) + " " + pad(inOut(r.inside_minmax), 7) +
                               (all_in               ? ""
                                : r.inside_quantiles ? "  <- outside an envelope"
                                                     : "  <== OUTSIDE the quantile envelope");
      std::printf("%s\n", ppsim::cli::rstrip(line).c_str());
    }
  }
  if (!c.notes.empty()) std::printf("\n");
  for (const std::string& n : c.notes) std::printf("  note: %s\n", n.c_str());
  std::printf(
      "\n  verdict: %s (%zu of %zu test values outside the quantile envelope 0.135–99.865 %%; outside ±3σ: %zu, "
      "outside min–max: %zu)%s\n",
      c.verdict().c_str(), c.outside_quantiles, c.rows.size(), c.outside_3sigma, c.outside_minmax,
      c.illustrative ? " [ILLUSTRATIVE test data, not measurements]" : "");
}

}  // namespace

namespace ppsim::cli {

Command addCompareCommand(CLI::App& app) {
  struct Args {
    std::string study, tests;
    bool strict = false, quiet = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* sub =
      app.add_subcommand("compare", "Compare a study's key-time envelopes with drop-test data; store the result in the study");
  sub->add_option("study", a->study, "The study file (ppsim mc --out; docs/output.md)")->required();
  sub->add_option("tests", a->tests, "Drop-test CSV: drop_id,event,time_s (data/hcads/README.md)")->required();
  sub->add_flag("--strict", a->strict, "Exit 1 when any test value lies outside the 0.135–99.865 % quantile envelope");
  sub->add_flag("-q,--quiet", a->quiet, "Print nothing but errors and warnings");
  sub->footer(
      "Per key time and phase duration: the envelopes mean ± 3σ, 0.135–99.865 % quantiles and min–max over the\n"
      "ok runs, each test value inside or outside, its z-score and percentile rank; written to the study's\n"
      "/comparison (replacing an earlier one; the file is replaced atomically). docs/compare_check.md.\n"
      "Exit codes: 0 done, 1 with --strict when a value lies outside the quantile envelope (or an I/O error),\n"
      "2 bad input (a CSV error names file, line and column; a study without /statistics must be --resume'd).");
  return {sub, [a]() {
            const analysis::StudyView sv = analysis::readStudyView(a->study);
            const analysis::TestData td = analysis::readTestCsv(a->tests);
            const analysis::Comparison c = analysis::compareStudy(sv, td);
            analysis::writeComparison(a->study, c, isoNow());
            if (a->quiet) {
              for (const std::string& w : c.warnings) std::printf("warning: %s\n", w.c_str());
              if (c.illustrative) printIllustrative(td.path);
            } else {
              printComparison(sv, td, c);
              std::printf("  wrote %s:/comparison\n", a->study.c_str());
              if (c.illustrative) printIllustrative(td.path);
            }
            return a->strict && c.outside_quantiles > 0 ? 1 : 0;
          }};
}

}  // namespace ppsim::cli
