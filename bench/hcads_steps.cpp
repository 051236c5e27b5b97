// Where the steps of a staged drop go (bench/README.md, "Stiff phases"): the run of `ppsim run <config>` stage by
// stage with Simulator::step(), each accepted step's size and rejections, summarised between consecutive key
// times; and the stiffest modes of the system at a probe time: the eigenvalues of the Jacobian of the right-hand
// side (central differences), so that h·|λ| of the steps there shows whether an explicit step is stability-limited
// (dopri5's boundary: |h λ| ≈ 3.3 on the imaginary and on the negative real axis).
//   hcads_steps <config.toml> [probe time [s], default 45] [integrator] [rtol atol max_step] [--csv file]
// The optional integrator and tolerances replace the file's [simulation] values (all stages).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "core/config/config.hpp"
#include "core/errors.hpp"
#include "core/stages.hpp"

using namespace ppsim;

namespace {

struct StepRecord {
  double t0, t1;
  long rejected;
};

// x = (q, q̇, X of the distance-filling canopies, W_nc) of the Simulator's current state (its layout, simulator.cpp).
Eigen::VectorXd packState(const Model& m, const State& s) {
  std::vector<double> fill;
  for (std::size_t p = 0; p < m.parachutes.size(); ++p)
    if (m.parachutes[p].fillsByDistance()) fill.push_back(s.fill_distance[static_cast<Eigen::Index>(p)]);
  const int nq = m.nq(), nf = static_cast<int>(fill.size());
  Eigen::VectorXd x(2 * nq + nf + 1);
  x.head(nq) = s.q;
  x.segment(nq, nq) = s.qd;
  for (int k = 0; k < nf; ++k) x[2 * nq + k] = fill[static_cast<std::size_t>(k)];
  x[x.size() - 1] = 0.0;
  return x;
}

void printModes(Simulator& sim, const Model& m, const std::vector<StepRecord>& steps) {
  const Eigen::VectorXd x = packState(m, sim.state());
  const double t = sim.state().t;
  const int n = static_cast<int>(x.size());
  Eigen::MatrixXd J(n, n);
  Eigen::VectorXd xp = x, fp(n), fm(n);
  for (int j = 0; j < n; ++j) {
    const double d = 1e-6 * std::max(1.0, std::abs(x[j]));
    xp[j] = x[j] + d;
    sim.derivative(t, xp, fp);
    xp[j] = x[j] - d;
    sim.derivative(t, xp, fm);
    xp[j] = x[j];
    J.col(j) = (fp - fm) / (2.0 * d);
  }
  Eigen::EigenSolver<Eigen::MatrixXd> es(J, false);
  std::vector<std::complex<double>> ev(es.eigenvalues().data(), es.eigenvalues().data() + n);
  std::sort(ev.begin(), ev.end(), [](auto a, auto b) { return std::abs(a) > std::abs(b); });
  std::printf("Jacobian of the RHS at t = %.3f s (dim %d, central differences): the largest |lambda| [1/s]\n", t, n);
  for (int k = 0; k < std::min(n, 10); ++k)
    std::printf("  %12.1f %+12.1fi   |lambda| %10.1f   (omega = %.1f rad/s, zeta = %.3f)\n", ev[k].real(), ev[k].imag(),
                std::abs(ev[k]), std::abs(ev[k]), -ev[k].real() / std::abs(ev[k]));
  const double lmax = std::abs(ev[0]);
  // h |lambda_max| of the accepted steps in the second before the probe.
  std::vector<double> hl;
  for (const StepRecord& s : steps)
    if (s.t1 > t - 1.0 && s.t1 <= t) hl.push_back((s.t1 - s.t0) * lmax);
  std::sort(hl.begin(), hl.end());
  if (!hl.empty())
    std::printf("steps in [t-1, t]: %zu; h*|lambda_max|: min %.2f, median %.2f, max %.2f\n", hl.size(), hl.front(),
                hl[hl.size() / 2], hl.back());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: hcads_steps <config.toml> [probe t] [integrator [rtol atol max_step]] [--csv file]\n");
    return 2;
  }
  std::vector<std::string> args(argv + 1, argv + argc);
  std::string csv;
  for (std::size_t i = 0; i + 1 < args.size(); ++i)
    if (args[i] == "--csv") {
      csv = args[i + 1];
      args.erase(args.begin() + static_cast<long>(i), args.begin() + static_cast<long>(i) + 2);
      break;
    }
  StagedModel sm = loadStagedModelFile(args[0]);
  const double probe = args.size() > 1 ? std::atof(args[1].c_str()) : 45.0;
  for (LoadedModel& lm : sm.stages) {
    if (args.size() > 2) lm.settings.integrator = args[2];
    if (args.size() > 5) {
      lm.settings.rtol = std::atof(args[3].c_str());
      lm.settings.atol = std::atof(args[4].c_str());
      lm.settings.max_step = std::atof(args[5].c_str());
    }
  }
  const auto& set = sm.stages.front().settings;
  std::printf("%s: %s, rtol %g, atol %g, max_step %g\n", args[0].c_str(), set.integrator.c_str(), set.rtol, set.atol,
              set.max_step);
  std::vector<StepRecord> steps;
  steps.reserve(200000);
  std::vector<KeyTime> keys;
  State state = sm.stages.front().initial_state;
  std::size_t k = 0;
  bool probed = false;
  double cpu = 0.0;
  for (;;) {
    const LoadedModel& lm = sm.stages[k];
    Simulator sim(lm.model, lm.settings, state);
    long rej = 0;
    const auto c0 = std::clock();
    while (!sim.ended() && sim.state().t < lm.settings.end_time) {
      const double t0 = sim.state().t;
      sim.step();
      steps.push_back({t0, sim.state().t, sim.rejectedSteps() - rej});
      rej = sim.rejectedSteps();
      if (!probed && sim.state().t >= probe) {
        cpu += static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
        printModes(sim, lm.model, steps);
        probed = true;
      }
    }
    if (!probed) cpu += static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    keys.insert(keys.end(), sim.keyTimes().begin(), sim.keyTimes().end());
    if (!sim.ended() || sim.keyTimes().empty()) break;
    const Event& last = lm.model.events[static_cast<std::size_t>(lm.model.findEvent(sim.keyTimes().back().name))];
    if (last.next_stage.empty()) break;
    std::size_t next = 0;
    while (next < sm.names.size() && sm.names[next] != last.next_stage) ++next;
    const std::vector<BodyState> bs = findBodyStates(lm.model, sim.evaluateNow());
    state = mapStageState(lm.model, bs, sm.stages[next].model, sm.stages[next].initial, sim.state().t);
    k = next;
  }
  long total_rej = 0;
  for (const StepRecord& s : steps) total_rej += s.rejected;
  std::printf("%zu steps (+%ld rejected) to t = %.3f s\n", steps.size(), total_rej, steps.empty() ? 0.0 : steps.back().t1);
  // Per interval between consecutive key times.
  std::vector<std::pair<double, std::string>> marks{{0.0, "start"}};
  for (const KeyTime& kt : keys) marks.emplace_back(kt.time, kt.name);
  marks.emplace_back(1e300, "end");
  std::printf("%-22s %9s %9s %7s %5s %10s %10s %10s\n", "from key time", "t [s]", "to [s]", "steps", "rej", "h min [s]",
              "h med [s]", "h max [s]");
  for (std::size_t i = 0; i + 1 < marks.size(); ++i) {
    std::vector<double> h;
    long r = 0;
    for (const StepRecord& s : steps)
      if (s.t1 > marks[i].first && s.t1 <= marks[i + 1].first) {
        h.push_back(s.t1 - s.t0);
        r += s.rejected;
      }
    if (h.empty()) continue;
    std::sort(h.begin(), h.end());
    std::printf("%-22s %9.3f %9.3f %7zu %5ld %10.2e %10.2e %10.2e\n", marks[i].second.c_str(), marks[i].first,
                std::min(marks[i + 1].first, steps.back().t1), h.size(), r, h.front(), h[h.size() / 2], h.back());
  }
  if (!csv.empty()) {
    FILE* f = std::fopen(csv.c_str(), "w");
    if (!f) return 1;
    std::fprintf(f, "t_start,t_end,h,rejected\n");
    for (const StepRecord& s : steps) std::fprintf(f, "%.9f,%.9f,%.6e,%ld\n", s.t0, s.t1, s.t1 - s.t0, s.rejected);
    std::fclose(f);
  }
  return 0;
}
