// `ppsim report STUDY.h5 -o DIR [--tests CSV] [--cargo BODY] [--calibration CALIB.h5]`: the envelope report of a dispersion study
// (docs/report.md). The figures and the page are drawn by analysis/report/make_report.py, run with
// Debian's /usr/bin/python3 (h5py, numpy, matplotlib); this command finds the script, runs it without a
// shell and passes its exit code through (0 done, 2 bad input, 1 anything else).
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "analysis/check.hpp"
#include "analysis/view_page.hpp"
#include "core/errors.hpp"
#include "app/commands.hpp"
#include "montecarlo/io/h5.hpp"
#include "montecarlo/io/study_layout.hpp"

extern char** environ;

namespace ppsim::cli {

namespace {

struct ReportArgs {
  std::string study, out, tests, cargo, calibration;
};

std::string envOr(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

// The report script: PPSIM_REPORT_SCRIPT if set; beside an installed ppsim, <prefix>/share/ppsim/report; else the
// source tree's (a build tree's ppsim).
std::string findReportScript() {
  const char* env = std::getenv("PPSIM_REPORT_SCRIPT");
  if (env && *env) return env;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed = exe.parent_path().parent_path() / "share/ppsim/report/make_report.py";
    if (std::filesystem::is_regular_file(installed, ec)) return installed.string();
  }
  return PPSIM_REPORT_SCRIPT_DEFAULT;
}

// The 3-D view of run 0 (ppsim view, docs/view.md) beside the report, when the study kept its trajectory: its
// file name in the report's directory, or "" (with the reason on stderr) when there is none.
std::string writeNominalView(const ReportArgs& a) {
  static const char* kName = "view_run0.html";
  bool kept = false;
  try {
    const h5::Handle f = openStudy(a.study, StudyAccess::ReadOnly);
    kept = h5::exists(f.id(), layout::trajectoryGroup(0) + "/" + layout::kTrajectoryTime);
  } catch (const std::exception&) {
    return "";  // not a study: the report says so
  }
  if (!kept) {
    std::printf("  no 3-D view: the study kept no trajectory of run 0\n");
    return "";
  }
  try {
    const analysis::ViewData v = analysis::readViewData(a.study, 0);
    const std::string page = analysis::makeViewPage(v, analysis::readThreeJs());
    std::filesystem::create_directories(a.out);
    analysis::writeTextAtomically((std::filesystem::path(a.out) / kName).string(), page);
    return kName;
  } catch (const std::exception& e) {
    // A damaged study is bad input for the whole report (it would fail on the same dataset): one message.
    if (std::string(e.what()).find(": damaged: ") != std::string::npos) throw ppsim::ConfigError(e.what());
    std::fprintf(stderr, "ppsim report: warning: no 3-D view of run 0: %s\n", e.what());
    return "";
  }
}

int runReport(const ReportArgs& a) {
  const std::string script = findReportScript();
  const std::string python = envOr("PPSIM_REPORT_PYTHON", "/usr/bin/python3");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(script, ec)) {
    std::fprintf(stderr,
                 "ppsim report: cannot find the report script %s (set PPSIM_REPORT_SCRIPT to analysis/report/make_report.py)\n",
                 script.c_str());
    return 1;
  }
  std::vector<std::string> args{python, script, a.study, "-o", a.out};
  const std::string view = writeNominalView(a);
  if (!view.empty()) args.insert(args.end(), {"--view", view});
  if (!a.tests.empty()) args.insert(args.end(), {"--tests", a.tests});
  if (!a.cargo.empty()) args.insert(args.end(), {"--cargo", a.cargo});
  if (!a.calibration.empty()) args.insert(args.end(), {"--calibration", a.calibration});
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  std::printf("ppsim report %s -> %s\n", a.study.c_str(), a.out.c_str());
  std::fflush(stdout);
  pid_t pid = 0;
  const int err = posix_spawn(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ);
  if (err != 0) {
    std::fprintf(stderr,
                 "ppsim report: cannot run %s: %s (the report needs Debian's python3 with h5py, numpy and matplotlib: "
                 "scripts/setup installs them)\n",
                 python.c_str(), std::strerror(err));
    return 1;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      std::fprintf(stderr, "ppsim report: waiting for %s: %s\n", python.c_str(), std::strerror(errno));
      return 1;
    }
  }
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : 1;
  if (rc == 0) std::printf("  report: %s\n", (std::filesystem::path(a.out) / "report.html").string().c_str());
  return rc;
}

}  // namespace

Command addReportCommand(CLI::App& app) {
  auto a = std::make_shared<ReportArgs>();
  CLI::App* sub =
      app.add_subcommand("report", "Write the envelope report of a dispersion study: DIR/report.html with PNG figures");
  sub->add_option("study", a->study, "The study file of ppsim mc (docs/output.md)")->required();
  sub->add_option("-o,--out", a->out, "The report's directory (made if missing; report.html and fig*.png are replaced)")
      ->required();
  sub->add_option("--tests", a->tests, "Drop-test data to overlay: CSV drop_id,event,time_s (data/hcads/README.md)");
  sub->add_option("--calibration", a->calibration, "A calibration file of ppsim calibrate: adds its section (docs/calibrate.md)");
  sub->add_option("--cargo", a->cargo, "The body whose attitude and landing point are shown (default: the heaviest body)");
  sub->footer(
      "Figures: trajectories with envelopes, cargo attitude, phase durations and key times against the test data,\n"
      "key-time histograms and CDFs, peak line forces, landing scatter with 1/2/3-sigma ellipses, Spearman and\n"
      "partial rank correlations of inputs and key times, convergence of mean and sigma (docs/report.md).\n"
      "Drawn by analysis/report/make_report.py with /usr/bin/python3 (override: PPSIM_REPORT_SCRIPT,\n"
      "PPSIM_REPORT_PYTHON). Exit codes: 0 done, 2 bad input (no such file, not a study, bad test data), 1 other errors.");
  return {sub, [a] { return runReport(*a); }};
}

}  // namespace ppsim::cli
