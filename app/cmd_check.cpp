// `ppsim check STUDY --baseline FILE [--write-baseline]`: the regression gate of a study's key times, phase
// durations and selected outputs (mean and σ) against a baseline; `--write-baseline` makes the baseline
// from the study (docs/compare_check.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "analysis/check.hpp"
#include "analysis/requirements.hpp"
#include "montecarlo/io/study_layout.hpp"
#include "app/commands.hpp"
#include "app/table_text.hpp"
#include "core/errors.hpp"
#include "montecarlo/io/run_output.hpp"

namespace {

using namespace ppsim;

std::string num(const char* f, double v) {
  if (std::isnan(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string unitSuffix(const std::string& u) { return u.empty() ? std::string() : " " + u; }

// What an underpowered quantity can and cannot see, and what would let it.
std::string underpoweredText(const analysis::CheckRow& r) {
  const analysis::Detectability& d = r.detect;
  const std::string u = unitSuffix(r.unit);
  std::string s = "underpowered:";
  if (d.mean_underpowered) {
    s += " sees a mean shift of " + num("%.3g", d.shift) + u + " (tolerance " + num("%.3g", r.tolerance.abs_mean) + u + "); ";
    s += std::isfinite(d.runs_for_tolerance)
             ? num("%.0f", d.runs_for_tolerance) + " runs would see the tolerance against this baseline"
             : "no study sees the tolerance against this baseline (its own SE is too large)";
    s += ", " + num("%.0f", d.runs_both) + " runs each with a new baseline";
  }
  if (d.sigma_underpowered)
    s += std::string(d.mean_underpowered ? ";" : "") + " sees σ ratios outside [" + num("%.3f", d.ratio.lo) + ", " +
         num("%.3f", d.ratio.hi) + "], i.e. σ changes of " + num("%.3g", (d.ratio.hi - 1.0) * r.base->std) + u + " (tolerance " +
         num("%.3g", r.tolerance.abs_std) + u + ")";
  return s;
}

std::string powerSummary(const analysis::CheckReport& rep, bool require_power) {
  if (rep.underpowered == 0) return "power: every compared quantity sees a shift of its tolerance";
  return std::to_string(rep.underpowered) + " underpowered (the study is too small to see a shift of their tolerance with " +
         num("%g", 100.0 * rep.power) + " % power)" + (require_power ? " -> exit 1 (--require-power)" : "");
}

void printReport(const analysis::StudyView& sv, const analysis::Baseline& b, const analysis::CheckReport& rep,
                 bool require_power) {
  std::printf("ppsim check %s --baseline %s\n", sv.info.path.c_str(), b.path.c_str());
  std::printf("  study: %zu runs, %zu ok; baseline: %zu quantities\n", sv.info.runs, sv.info.ok, b.entries.size());
  std::printf(
      "  MOVED = statistically significant AND beyond the engineering tolerance: mean |shift| > z-limit·SE with\n"
      "  SE = √(se_base² + se_new²) and |shift| > abs_mean; or σ ratio outside the F bounds and |Δσ| > abs_std.\n");
  std::size_t w = 8;
  for (const analysis::CheckRow& r : rep.rows) w = std::max(w, r.label().size());
  using ppsim::cli::pad;
  const auto line = [&](const std::string& q, const std::string& unit, const std::string& bm, const std::string& nm,
                        const std::string& shift, const std::string& shift_se, const std::string& zl, const std::string& bs,
                        const std::string& ns, const std::string& ratio, const std::string& bounds, const std::string& detect,
                        const std::string& verdict) {
    std::printf("%s\n",
                ppsim::cli::rstrip("  " + pad(q, w) + " " + pad(unit, 4) + " " + pad(bm, 11, true) + " " + pad(nm, 11, true) +
                                   " " + pad(shift, 10, true) + " " + pad(shift_se, 9, true) + " " + pad(zl, 7, true) + " " +
                                   pad(bs, 10, true) + " " + pad(ns, 10, true) + " " + pad(ratio, 8, true) + " " +
                                   pad(bounds, 17, true) + " " + pad(detect, 10, true) + "  " + verdict)
                    .c_str());
  };
  std::printf("\n");
  line("quantity", "unit", "base mean", "new mean", "shift", "shift/SE", "z-limit", "base σ", "new σ", "σ ratio", "ratio bounds",
       "detects", "verdict");
  for (const analysis::CheckRow& r : rep.rows) {
    const double nan = std::nan("");
    const double bm = r.base ? r.base->mean : nan, nm = r.now ? r.now->mean : nan;
    const double bs = r.base ? r.base->std : nan, ns = r.now ? r.now->std : nan;
    const bool compared = r.verdict == analysis::Verdict::Ok || r.verdict == analysis::Verdict::Moved;
    const analysis::QuantityCheck& c = r.check;
    const std::string bounds = compared ? "[" + num("%.3f", c.bounds.lo) + ", " + num("%.3f", c.bounds.hi) + "]" : "-";
    line(r.label(), r.unit, num("%.5g", bm), num("%.5g", nm), compared ? num("%+.3g", c.shift) : "-",
         compared ? num("%+.2f", c.shift_se) : "-", num("%.3g", r.tolerance.mean_z), num("%.4g", bs), num("%.4g", ns),
         compared ? num("%.3f", c.ratio) : "-", bounds, compared ? num("%.3g", r.detect.shift) : "-",
         std::string(analysis::verdictName(r.verdict)) + (compared && r.detect.underpowered() ? ", underpowered" : ""));
    if (!r.why.empty() && r.verdict != analysis::Verdict::New) std::printf("  %s   %s\n", pad("", w).c_str(), r.why.c_str());
    if (compared && r.detect.underpowered()) std::printf("  %s   %s\n", pad("", w).c_str(), underpoweredText(r).c_str());
  }
  std::printf(
      "\n  detects: the smallest mean shift this check catches with %g %% power, (z-limit + z_power)·SE; a quantity is\n"
      "  underpowered when that exceeds abs_mean, or the σ change it catches exceeds abs_std.\n",
      100.0 * rep.power);
  std::printf("\n  summary: %zu quantities: %zu ok, %zu MOVED, %zu NEW, %zu MISSING -> %s\n", rep.rows.size(), rep.ok, rep.moved,
              rep.added, rep.missing, rep.regressed() ? "REGRESSION (exit 1)" : "no regression");
  std::printf("  %s\n", powerSummary(rep, require_power).c_str());
}

}  // namespace

namespace ppsim::cli {

Command addCheckCommand(CLI::App& app) {
  struct Args {
    std::string study, baseline, requirements;
    std::vector<std::string> outputs;
    double power = analysis::kDefaultPower;
    bool write = false, quiet = false, require_power = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "check", "Regression gate: a study's key times and phases (mean, σ) against a baseline, and its requirements");
  sub->add_option("study", a->study, "The study file (ppsim mc --out; docs/output.md)")->required();
  sub->add_option("--baseline", a->baseline, "The baseline (TOML; docs/compare_check.md)");
  sub->add_option("--requirements", a->requirements,
                  "A file of [[requirement]] tables (docs/dispersions.md), checked besides the study's own");
  sub->add_flag("--write-baseline", a->write,
                "Write the baseline from the study instead (atomically; keeps the tolerances of an existing baseline file)");
  sub->add_option("--output", a->outputs, "With --write-baseline: also gate this /outputs quantity (repeatable)");
  sub->add_option("--power", a->power, "The power at which `detects` and `underpowered` are computed (default 0.9)")
      ->check(CLI::Range(0.5, 0.999999));
  sub->add_flag("--require-power", a->require_power,
                "Exit 1 when a quantity is underpowered (the study cannot see a shift of its tolerance)");
  sub->add_flag("-q,--quiet", a->quiet, "Print only the summary line and what moved");
  sub->footer(
      "A mean or σ regresses only when its change is statistically significant (shift in standard errors; σ ratio\n"
      "against F-distribution bounds) AND larger than the engineering tolerance. Quantities of the baseline the\n"
      "study lacks are MISSING (a regression); those of the study the baseline lacks are NEW (listed, not a regression).\n"
      "Requirements: the [[requirement]]s of the study's dispersion file and of --requirements; NOT MET is exit 1.\n"
      "Exit codes: 0 no regression (or baseline written), 1 regression, a requirement not met, underpowered with\n"
      "--require-power (or an I/O error), 2 bad input.");
  return {sub, [a]() {
            const analysis::StudyView sv = analysis::readStudyView(a->study);
            if (a->write) {
              if (a->baseline.empty()) throw ConfigError("--write-baseline: expected --baseline FILE, the file to write");
              std::unique_ptr<analysis::Baseline> previous;
              if (std::filesystem::exists(a->baseline)) {
                try {
                  previous = std::make_unique<analysis::Baseline>(analysis::readBaseline(a->baseline));
                } catch (const ConfigError& e) {
                  throw ConfigError(
                      std::string(e.what()) +
                      " (--write-baseline keeps the tolerances of an existing baseline: fix it, or remove it to start afresh)");
                }
              }
              const std::string text = analysis::formatBaseline(sv, a->outputs, previous.get(),
                                                                "ppsim " PPSIM_VERSION " check --write-baseline, " + isoNow());
              analysis::writeTextAtomically(a->baseline, text);
              const analysis::Baseline written = analysis::parseBaseline(text, a->baseline);
              if (!a->quiet)
                std::printf("ppsim check: wrote %s: %zu quantities of %s (%zu ok runs)%s\n", a->baseline.c_str(),
                            written.entries.size(), a->study.c_str(), sv.info.ok,
                            previous ? ", with the tolerances of the previous baseline" : "");
              return 0;
            }
            if (!a->outputs.empty())
              throw ConfigError("--output: expected with --write-baseline only (a check gates the outputs its baseline names)");
            std::vector<analysis::RequirementResult> reqs;
            {
              const h5::Handle f = openStudy(a->study, StudyAccess::ReadOnly);
              reqs = analysis::evaluateStudyRequirements(f.id());
              if (!a->requirements.empty()) {
                const auto more = analysis::evaluateRequirements(f.id(), analysis::readRequirementsFile(a->requirements));
                reqs.insert(reqs.end(), more.begin(), more.end());
              }
            }
            if (a->baseline.empty() && reqs.empty())
              throw ConfigError(
                  "ppsim check: expected --baseline FILE, --requirements FILE, or a study whose dispersion file has "
                  "[[requirement]] tables; found none of them");
            std::size_t not_met = 0;
            for (const auto& r : reqs) not_met += r.verdict == analysis::RequirementVerdict::NotMet ? 1 : 0;
            bool failed = not_met > 0;
            if (!a->baseline.empty()) {
              const analysis::Baseline b = analysis::readBaseline(a->baseline);
              const analysis::CheckReport rep = analysis::checkStudy(sv, b, a->power);
              if (a->quiet) {
                for (const analysis::CheckRow& r : rep.rows)
                  if (analysis::isRegression(r.verdict))
                    std::printf("%s %s: %s\n", analysis::verdictName(r.verdict), r.label().c_str(), r.why.c_str());
                std::printf("ppsim check: %zu quantities: %zu ok, %zu MOVED, %zu NEW, %zu MISSING -> %s; %s\n", rep.rows.size(),
                            rep.ok, rep.moved, rep.added, rep.missing, rep.regressed() ? "REGRESSION" : "no regression",
                            powerSummary(rep, a->require_power).c_str());
              } else {
                printReport(sv, b, rep, a->require_power);
              }
              failed = failed || rep.regressed() || (a->require_power && rep.underpowered > 0);
            }
            if (!reqs.empty()) {
              if (!a->quiet)
                std::printf("\n  requirements (failed runs count as violations unless a requirement says otherwise)\n%s",
                            analysis::formatRequirementResults(reqs, "    ").c_str());
              std::printf("  requirements: %zu, %zu NOT MET%s\n", reqs.size(), not_met, not_met ? " (exit 1)" : "");
            }
            return failed ? 1 : 0;
          }};
}

}  // namespace ppsim::cli
