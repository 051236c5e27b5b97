// Lines beyond the linear spring (core/forces.hpp, Line in core/model.hpp): the load-elongation table
// (equal to the linear line when the table is linear; its potential is its integral; energy conserved on
// a non-linear table; a hanging mass settles where the table says), breaking (the threshold; the implicit
// "<line>.broke" event located at closed-form instants, the free fall after it, the energy it takes, staged
// runs), and sling bridles (paper §III.C, Eqs. 28-31): a payload hung by four unequal lines from one
// confluence point settles at the static attitude solved independently here.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/config/config.hpp"
#include "core/data.hpp"
#include "core/dynamics.hpp"
#include "core/errors.hpp"
#include "core/forces.hpp"
#include "core/initial.hpp"
#include "core/kinematics.hpp"
#include "core/model.hpp"
#include "core/simulator.hpp"
#include "core/stages.hpp"
#include "tests/support/builders.hpp"
#include "tests/support/compare.hpp"

using namespace ppsim;
using namespace ppsim::test;

namespace {

constexpr double kG = 9.80665;  // the Model's default gravity [m/s^2]

LoadElongationTable makeTable(std::vector<double> e, std::vector<double> f) {
  LoadElongationTable t;
  t.elongation = std::move(e);
  t.force = std::move(f);
  return t;
}

// A stiffening curve: segment slopes 5000, 10000, 15000, 20000 N/m.
LoadElongationTable stiffeningTable() { return makeTable({0.0, 0.01, 0.02, 0.04, 0.08}, {0.0, 50.0, 150.0, 450.0, 1250.0}); }

// ---- The table's force and potential.

TEST(LineTable, ALinearTableIsTheLinearLine) {
  const double k = 3000.0;
  Line lin = makeCableLine("lin", 0, k, 20.0, 1.5, true);
  Line tab = lin;
  tab.stiffness = 0.0;
  tab.table = makeTable({0.0, 0.05, 0.2}, {0.0, 0.05 * k, 0.2 * k});
  for (double e : {-0.1, 0.0, 0.01, 0.05, 0.13, 0.2, 0.35}) {  // slack, on the rows, between, beyond the last
    EXPECT_NEAR(findLineElasticForce(tab, e), e > 0.0 ? k * e : 0.0, 1e-12 * k) << e;
    EXPECT_NEAR(findLineElasticEnergy(tab, e), e > 0.0 ? 0.5 * k * e * e : 0.0, 1e-12 * k) << e;
    for (double rate : {-2.0, 0.3})
      EXPECT_NEAR(findLineTension(tab, 1.5 + e, rate), findLineTension(lin, 1.5 + e, rate), 1e-12 * k) << e << " " << rate;
  }
}

TEST(LineTable, ForceInterpolatesAndEnergyIsItsIntegral) {
  Line l = makeCableLine("l", 0, 0.0, 0.0, 2.0, true);
  l.table = stiffeningTable();
  EXPECT_DOUBLE_EQ(findLineElasticForce(l, 0.03), 300.0);   // halfway between 150 and 450
  EXPECT_DOUBLE_EQ(findLineElasticForce(l, 0.10), 1650.0);  // the last segment extended: 1250 + 20000·0.02
  // The potential against Simpson's rule on the interpolated force: exact on each linear piece, since for
  // these e every knot falls on an even node of the grid.
  for (double e : {0.005, 0.02, 0.04, 0.08, 0.1}) {
    const int n = 4000;
    double s = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      s += w * findLineElasticForce(l, e * i / n);
    }
    const double simpson = s * e / (3.0 * n);
    EXPECT_NEAR(findLineElasticEnergy(l, e), simpson, 1e-9 * simpson) << e;
  }
  // And dV/de = f by central differences, away from the knots.
  for (double e : {0.004, 0.015, 0.03, 0.06, 0.09}) {
    const double h = 1e-7;
    const double dv = (findLineElasticEnergy(l, e + h) - findLineElasticEnergy(l, e - h)) / (2.0 * h);
    EXPECT_NEAR(dv, findLineElasticForce(l, e), 1e-6 * findLineElasticForce(l, e)) << e;
  }
}

// ---- Dynamics on a table line: an elastic pendulum (cable VGC with the line along d, Eq. 18).

struct TablePendulum {
  double m = 2.0, l0 = 1.5;
  Model make(const LoadElongationTable& table, double k, double damping) const {
    Model md;
    addVirtualBody(md, "bob", -1, VgcType::Cable, Vector3d::Zero(), rotZ(M_PI));  // hangs down
    addBody(md, "bob", 0, m, Vector3d::Zero(), Matrix3d::Zero());
    Line line = makeCableLine("line", 0, k, damping, l0, true);
    line.table = table;
    md.lines.push_back(line);
    md.finalize();
    return md;
  }
  State initial(const Model& md) const {
    State s(md);
    s.q = Eigen::Vector3d(0.1, l0 + 0.06, 0.5);  // stretched 6 cm: through three rows of the table
    s.qd = Eigen::Vector3d(0.2, 0.0, -0.3);
    return s;
  }
};

TEST(LineTable, PendulumOnALinearTableMovesAsOnTheLinearLine) {
  const TablePendulum p;
  const double k = 4000.0;
  const Model lin = p.make(LoadElongationTable{}, k, 5.0);
  const Model tab = p.make(makeTable({0.0, 0.02, 0.1}, {0.0, 0.02 * k, 0.1 * k}), 0.0, 5.0);
  SimulationSettings set;
  set.step = 1e-4;
  set.end_time = 1.0;
  Simulator a(lin, set, p.initial(lin)), b(tab, set, p.initial(tab));
  for (int i = 0; i < 10000; ++i) {
    a.step();
    b.step();
  }
  // The same arithmetic up to the interpolation's round-off: the trajectories agree to ~1e-12.
  EXPECT_TRUE(matricesNear(a.state().q, b.state().q, 1e-10));
  EXPECT_TRUE(matricesNear(a.state().qd, b.state().qd, 1e-10));
  EXPECT_NEAR(a.nonconservativeWork(), b.nonconservativeWork(), 1e-9);
  EXPECT_GT(std::abs(a.state().q[1] - p.initial(lin).q[1]), 1e-3);  // it did move
}

// Energy on the stiffening table: E_kin + E_pot − W_nc stays constant while the stretch crosses the knots.
// The force is continuous there but its slope jumps (and the line goes slack at e = 0), so each step that
// crosses a knot has a local error of O(h³) instead of O(h⁵), of a sign that depends on where the knot
// falls in the step: the drift falls roughly as h^2.3 (measured: ×258 and ×644 from h = 2e-4 to 1.25e-5).
// A potential that were not the integral of the force would leave a drift that does not fall with h.
struct TableRun {
  double drift = 0.0, line_energy_range = 0.0, stretch_max = 0.0, work_nc = 0.0;
};

TableRun runTablePendulum(double damping, double step) {
  const TablePendulum p;
  const Model md = p.make(stiffeningTable(), 0.0, damping);
  SimulationSettings set;
  set.step = step;
  set.end_time = 1.0;
  Simulator sim(md, set, p.initial(md));
  TableRun r;
  double e0 = 0.0, v_min = 1e300, v_max = -1e300;
  const long n = std::lround(set.end_time / step);
  runSteps(sim, n, n / 1000, [&](Simulator& s, long k) {
    const Data& d = s.evaluateNow();
    const double b = computeKineticEnergy(md, d) + d.forces.potential - s.nonconservativeWork();
    if (k == 0) e0 = b;
    r.drift = std::max(r.drift, std::abs(b - e0));
    const double v_line = findLineElasticEnergy(md.lines[0], d.forces.line_length[0] - p.l0);
    v_min = std::min(v_min, v_line);
    v_max = std::max(v_max, v_line);
    r.stretch_max = std::max(r.stretch_max, d.forces.line_length[0] - p.l0);
  });
  r.line_energy_range = v_max - v_min;
  r.work_nc = sim.nonconservativeWork();
  return r;
}

TEST(LineTable, EnergyBalanceClosesOnANonLinearTable) {
  for (double damping : {0.0, 3.0}) {
    const TableRun coarse = runTablePendulum(damping, 2e-4), fine = runTablePendulum(damping, 1.25e-5);
    EXPECT_GT(fine.stretch_max, 0.04) << "the stretch must cross the table's rows up to the third";
    EXPECT_GT(fine.line_energy_range, 10.0);                               // energy really moved through the line [J]
    EXPECT_LT(fine.drift, coarse.drift / 100.0) << "damping " << damping;  // better than h^1.66 over a factor 16
    EXPECT_LT(fine.drift, 1e-7 * fine.line_energy_range);
    if (damping > 0.0) {
      EXPECT_LT(fine.work_nc, -0.1);
    }
    std::printf("table pendulum, c = %g: energy balance drift %.3g J (h = 2e-4), %.3g J (h = 1.25e-5), of %.3g J in the line\n",
                damping, coarse.drift, fine.drift, fine.line_energy_range);
  }
}

// ---- A mass hanging on a table line, loaded from a config (strain table), settles where f(e) = m g.

const char* kHangingOnATable = R"(
[simulation]
end_time = 6.0
step = 1e-3

[[virtual_body]]
name = "mass"
type = "cartesian"

[[body]]
name = "mass"
virtual_body = "mass"
mass = 10.0
position = [0.0, 8.0, 0.0]   # the line at its unstretched length

[[line]]
name = "line"
from = { ground = [0.0, 10.0, 0.0] }
to = { body = "mass" }
length = 2.0
damping = 120.0
breaking_strength = 2500.0
table = { strain = [0.0, 0.01, 0.03, 0.06], force = [0.0, 40.0, 150.0, 400.0] }
)";

TEST(LineTable, AHangingMassSettlesWhereTheTableSays) {
  const LoadedModel lm = loadModelString(kHangingOnATable, "hanging");
  const Line& l = lm.model.lines[0];
  ASSERT_EQ(l.table.elongation.size(), 4u);
  EXPECT_DOUBLE_EQ(l.table.elongation[2], 0.06);  // strain 0.03 of 2 m
  EXPECT_DOUBLE_EQ(l.breaking_strength, 2500.0);
  // m g = 98.0665 N lies on the segment (0.02 m, 40 N) – (0.06 m, 150 N).
  const double mg = 10.0 * kG;
  const double e_star = 0.02 + (mg - 40.0) / (150.0 - 40.0) * 0.04;
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  sim.run(nullptr);
  const Data& d = sim.evaluateNow();
  EXPECT_NEAR(d.forces.line_length[0] - 2.0, e_star, 1e-9);
  EXPECT_NEAR(d.forces.line_tension[0], mg, 1e-6);
  EXPECT_NEAR(sim.state().q[1], 8.0 - e_star, 1e-9);
}

// ---- Breaking strength: the threshold, statically and in a run.

TEST(LineBreaking, ReachesBreakingAtTheStrength) {
  Model m;
  m.gravity.setZero();
  addVirtualBody(m, "mass", -1, VgcType::Cartesian);
  addBody(m, "mass", 0, 2.0, Vector3d::Zero(), Matrix3d::Zero());
  const double k = 800.0, l0 = 1.0;
  m.lines.push_back(makePointLine("weak", {-1, Vector3d::Zero()}, {0, Vector3d::Zero()}, k, 0.0, l0, true));
  m.lines.push_back(makePointLine("strong", {-1, Vector3d::Zero()}, {0, Vector3d::Zero()}, k, 0.0, l0, true));
  m.lines[0].breaking_strength = 100.0;  // at a stretch of 0.125 m
  m.finalize();
  Data d(m);
  State s(m);
  for (double stretch : {0.1, 0.124, 0.125, 0.13}) {
    s.q[0] = l0 + stretch;
    computeKinematics_BaseToTip(m, d, s);
    computeForces(m, d, s);
    EXPECT_EQ(lineReachesBreaking(m, d, 0), k * stretch >= 100.0) << stretch;
    EXPECT_NEAR(findLineBreakingMargin(m, d, 0), 100.0 - k * stretch, 1e-9);
    EXPECT_FALSE(lineReachesBreaking(m, d, 1));  // no breaking strength: +inf
    EXPECT_EQ(findLineBreakingMargin(m, d, 1), std::numeric_limits<double>::infinity());
  }
  s.discrete.line_cut = {1, 0};  // a cut line carries nothing, so it cannot break again
  computeForces(m, d, s);
  EXPECT_FALSE(lineReachesBreaking(m, d, 0));
}

// A mass leaves the end of a taut line at speed v (no gravity): the tension k v/ω sin ωt (ω = sqrt(k/m))
// reaches a strength B at t_b = asin(B ω/(k v))/ω. The implicit event "line.broke" (added by finalize to a
// model built in code too) fires there, located inside the step; the mass then coasts at v cos(ω t_b).
TEST(LineBreaking, ATautLineBreaksAtTheAnalyticInstantAndTheMassCoasts) {
  Model m;
  m.gravity.setZero();
  addVirtualBody(m, "mass", -1, VgcType::Cartesian);
  const double mass = 2.0, k = 800.0, v = 3.0, l0 = 1.0, B = 0.6 * v * std::sqrt(k * mass);
  addBody(m, "mass", 0, mass, Vector3d::Zero(), Matrix3d::Zero());
  m.lines.push_back(makePointLine("line", {-1, Vector3d::Zero()}, {0, Vector3d::Zero()}, k, 0.0, l0, true));
  m.lines[0].breaking_strength = B;
  m.finalize();
  ASSERT_EQ(m.events.size(), 1u);
  EXPECT_EQ(m.events[0].name, "line.broke");
  EXPECT_EQ(m.events[0].trigger, TriggerKind::LineBreak);
  m.finalize();  // idempotent: still one break event
  ASSERT_EQ(m.events.size(), 1u);
  State s(m);
  s.q[0] = l0;
  s.qd[0] = v;
  SimulationSettings set;
  set.step = 1e-4;
  set.end_time = 0.1;
  Simulator sim(m, set, s);
  sim.run(nullptr);
  const double w = std::sqrt(k / mass), t_b = std::asin(B * w / (k * v)) / w;
  ASSERT_EQ(sim.keyTimes().size(), 1u);
  EXPECT_EQ(sim.keyTimes()[0].name, "line.broke");
  EXPECT_NEAR(sim.keyTimes()[0].time, t_b, 1e-10);
  EXPECT_TRUE(sim.state().discrete.isLineCut(0));
  const double x_b = l0 + v / w * std::sin(w * t_b), u_b = v * std::cos(w * t_b);
  EXPECT_NEAR(sim.state().qd[0], u_b, 1e-9);
  EXPECT_NEAR(sim.state().q[0], x_b + u_b * (0.1 - t_b), 1e-9);
  EXPECT_EQ(sim.evaluateNow().forces.line_tension[0], 0.0);
}

namespace {

// A mass falling onto a slack, undamped elastic line from a fixed anchor: released at rest d0 below the
// anchor, it falls freely until the line is taut (after t_s = sqrt(2 (l0 − d0)/g), at v_s = g t_s), then
// the stretch x obeys m ẍ = m g − k x:
//   x(τ) = x_st + R sin(ωτ − ψ),  τ = t − t_s,  ω = sqrt(k/m),  x_st = g/ω²,  R = sqrt(x_st² + (v_s/ω)²),
//   ψ = atan2(x_st, v_s/ω),
// and the tension k x reaches B at τ_b = (ψ + asin((B/k − x_st)/R))/ω (if B < k (x_st + R), the peak). The
// mass leaves the break at the speed R ω cos(ωτ_b − ψ) downward, at B/k below the line's length, and
// falls freely from there.
std::string num(double v) {
  std::ostringstream os;
  os << std::setprecision(17) << v;
  return os.str();
}

struct DropOntoLine {
  double m = 2.0, k = 2000.0, l0 = 1.0, d0 = 0.5, B = 150.0, anchor = 10.0;
  double ts() const { return std::sqrt(2.0 * (l0 - d0) / kG); }
  double omega() const { return std::sqrt(k / m); }
  double xst() const { return kG / (omega() * omega()); }
  double amp() const { return std::hypot(xst(), kG * ts() / omega()); }
  double psi() const { return std::atan2(xst(), kG * ts() / omega()); }
  double peakTension() const { return k * (xst() + amp()); }
  double breakTime() const { return ts() + (psi() + std::asin((B / k - xst()) / amp())) / omega(); }
  double breakSpeed() const { return amp() * omega() * std::cos(omega() * (breakTime() - ts()) - psi()); }
  // After the break: height and vertical velocity of the mass.
  double y(double t) const {
    const double tau = t - breakTime();
    return anchor - l0 - B / k - breakSpeed() * tau - 0.5 * kG * tau * tau;
  }
  double vy(double t) const { return -breakSpeed() - kG * (t - breakTime()); }

  std::string config(const std::string& integrator, double strength) const {
    std::string c = "[simulation]\nend_time = 0.8\nstep = 1e-4\noutput_interval = 1e-3\nintegrator = \"" + integrator + "\"\n";
    if (integrator == "dopri5") c += "rtol = 1e-11\natol = 1e-12\nmax_step = 2e-3\n";
    c += "[[virtual_body]]\nname = \"mass\"\ntype = \"cartesian\"\n"
         "[[body]]\nname = \"mass\"\nvirtual_body = \"mass\"\nmass = " +
         num(m) + "\nposition = [0.0, " + num(anchor - d0) +
         ", 0.0]\n"
         "[[line]]\nname = \"line\"\nfrom = { ground = [0.0, " +
         num(anchor) +
         ", 0.0] }\nto = { body = \"mass\" }\n"
         "stiffness = " +
         num(k) + "\nlength = " + num(l0) + "\nbreaking_strength = " + num(strength) + "\n";
    return c;
  }
};

}  // namespace

TEST(LineBreaking, AFallOntoASlackLineBreaksAtTheClosedFormInstantThenFallsFreely) {
  const DropOntoLine drop;
  ASSERT_LT(drop.B, drop.peakTension());  // 150 N < 218.6 N: it breaks on the way down
  const double t_b = drop.breakTime();
  // rk4 at the project's default step h = 1e-4 s, dopri5 at rtol 1e-11. rk4 has no error control: the
  // kink of the force where the line turns taut falls inside a step and costs it O(h²) of phase (1.5e-9 s
  // here); after the break the acceleration jump B/m = 75 m/s² turns that into ~2e-7 m/s, so rk4's motion
  // after the break is held to 1e-6 against the closed form, dopri5's to 1e-8. Both: the break to 1e-8 s,
  // and only g after it (to rounding).
  for (const char* integrator : {"rk4", "dopri5"}) {
    const std::string label = integrator;
    const double tol_after = label == "rk4" ? 1e-6 : 1e-8;
    const LoadedModel lm = loadModelString(drop.config(integrator, drop.B), "drop");
    const int e_break = lm.model.findEvent("line.broke");  // implicit: the file names no such event
    ASSERT_GE(e_break, 0);
    EXPECT_EQ(lm.model.events[static_cast<std::size_t>(e_break)].cut_lines, std::vector<int>{0});
    Simulator sim(lm.model, lm.settings, lm.initial_state);
    const double e0 = sim.totalEnergy();
    Trajectory traj;
    sim.run(&traj);
    ASSERT_EQ(sim.keyTimes().size(), 1u) << label;
    const KeyTime& kt = sim.keyTimes().back();
    EXPECT_EQ(kt.name, "line.broke");
    const double dt = kt.time - t_b;
    EXPECT_LT(std::abs(dt), 1e-8) << label;
    // After the break the line carries nothing though it is stretched far past l0, and only g acts: the
    // velocity between any two rows after the break changes by −g Δt.
    const double t_end = sim.state().t, y = sim.state().q[1], vy = sim.state().qd[1];
    const Data& d = sim.evaluateNow();
    EXPECT_TRUE(sim.state().discrete.isLineCut(0));
    EXPECT_GT(d.forces.line_length[0], 2.0 * drop.l0);
    EXPECT_EQ(d.forces.line_tension[0], 0.0);
    const std::size_t ct = static_cast<std::size_t>(traj.column("t")), cv = static_cast<std::size_t>(traj.column("mass.vy")),
                      cf = static_cast<std::size_t>(traj.column("line.tension"));
    double g_only = 0.0, before = 0.0;
    for (std::size_t r = 1; r < traj.rows(); ++r) {
      const double t0 = traj.at(r - 1, ct), t1 = traj.at(r, ct);
      if (t1 < kt.time) {  // rows before the break show the line's own tension k (ℓ − ℓ0) while taut
        const double stretch = traj.at(r, static_cast<std::size_t>(traj.column("line.length"))) - drop.l0;
        before = std::max(before, std::abs(traj.at(r, cf) - drop.k * std::max(stretch, 0.0)));
      }
      if (t0 >= kt.time) g_only = std::max(g_only, std::abs(traj.at(r, cv) - traj.at(r - 1, cv) + kG * (t1 - t0)));
      if (t1 < kt.time && t1 > drop.ts() + 1e-3) {
        EXPECT_GT(traj.at(r, cf), 0.0) << label << " t = " << t1;  // taut and whole before the break
      }
      if (t1 >= kt.time) {
        EXPECT_EQ(traj.at(r, cf), 0.0) << label << " t = " << t1;
      }
    }
    EXPECT_LT(g_only, 1e-10) << label;
    // Energy: the elastic energy at the break, B²/(2k), left the system through W_nc (the only
    // non-conservative term of this run), and E − W_nc = E(0) at every row.
    const double e_el = drop.B * drop.B / (2.0 * drop.k);
    double worst = 0.0;
    const int ck = traj.column("energy.kinetic"), cp = traj.column("energy.potential"), cw = traj.column("energy.work_nc");
    for (std::size_t r = 0; r < traj.rows(); ++r)
      worst = std::max(worst, std::abs(traj.at(r, static_cast<std::size_t>(ck)) + traj.at(r, static_cast<std::size_t>(cp)) -
                                       traj.at(r, static_cast<std::size_t>(cw)) - e0));
    std::printf(
        "[ line break ] %-12s: t_break %.12f s vs %.12f (error %.1e s); after %.2f s of fall |y − y*| = %.1e m, "
        "|vy − vy*| = %.1e m/s, g only to %.1e m/s; W_nc + B²/2k = %.1e J; max |E − W_nc − E0| = %.1e J\n",
        label.c_str(), kt.time, t_b, dt, t_end - t_b, std::abs(y - drop.y(t_end)), std::abs(vy - drop.vy(t_end)), g_only,
        sim.nonconservativeWork() + e_el, worst);
    EXPECT_NEAR(y, drop.y(t_end), tol_after) << label;
    EXPECT_NEAR(vy, drop.vy(t_end), tol_after) << label;
    EXPECT_NEAR(sim.nonconservativeWork(), -e_el, 1e-8) << label;
    EXPECT_LT(worst, 1e-6 * e_el) << label;
    EXPECT_LT(before, 1e-9) << label;
  }
}

TEST(LineBreaking, ALineBelowItsStrengthNeverBreaks) {
  // The same drop with a strength 2 % above the peak tension k (x_st + R): the mass bounces on the line
  // (undamped) and the line holds; its tension peaks at the closed-form value.
  const DropOntoLine drop;
  const LoadedModel lm = loadModelString(drop.config("dopri5", 1.02 * drop.peakTension()), "holds");
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  const double e0 = sim.totalEnergy();
  Trajectory traj;
  sim.run(&traj);
  EXPECT_TRUE(sim.keyTimes().empty());
  EXPECT_FALSE(sim.state().discrete.isLineCut(0));
  double peak = 0.0;
  for (std::size_t r = 0; r < traj.rows(); ++r)
    peak = std::max(peak, traj.at(r, static_cast<std::size_t>(traj.column("line.tension"))));
  EXPECT_NEAR(peak / drop.peakTension(), 1.0, 1e-4);  // sampled every 1 ms near the peak: (ω·0.5 ms)²/2 ≈ 1e-4
  EXPECT_LT(peak, 1.02 * drop.peakTension());
  EXPECT_NEAR(sim.totalEnergy() - sim.nonconservativeWork(), e0, 1e-8 * e0);
  EXPECT_EQ(sim.nonconservativeWork(), 0.0);
}

TEST(LineBreaking, ACutOfATautLineMovesItsElasticEnergyIntoWnc) {
  // An event's cut of a taut line releases its elastic energy like a break does: E − W_nc is continuous.
  const DropOntoLine drop;
  std::string cfg = drop.config("rk4", 1e9);
  cfg += "[[event]]\nname = \"release\"\ntrigger = \"line_force\"\nline = \"line\"\nforce = 100.0\ncut = [\"line\"]\n";
  const LoadedModel lm = loadModelString(cfg, "cut");
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  const double e0 = sim.totalEnergy();
  sim.run(nullptr);
  ASSERT_EQ(sim.keyTimes().size(), 1u);
  EXPECT_EQ(sim.keyTimes()[0].name, "release");  // the line's own break event (at 1e9 N) did not fire
  EXPECT_NEAR(sim.nonconservativeWork(), -100.0 * 100.0 / (2.0 * drop.k), 1e-8);
  EXPECT_NEAR(sim.totalEnergy() - sim.nonconservativeWork(), e0, 1e-8 * e0);
}

TEST(LineBreaking, BreakEventsAreNamedAfterTheirLinesAndTheNamesAreReserved) {
  const DropOntoLine drop;
  // `after` and phases may name the implicit event; a user event may not take such a name.
  std::string cfg = drop.config("rk4", drop.B);
  cfg += "[[event]]\nname = \"later\"\ntrigger = \"after\"\nafter = \"line.broke\"\ndelay = 0.1\n";
  const LoadedModel lm = loadModelString(cfg, "after");
  ASSERT_EQ(lm.model.events.size(), 2u);
  EXPECT_EQ(lm.model.events[1].name, "line.broke");
  EXPECT_EQ(lm.model.events[0].event, 1);
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  sim.run(nullptr);
  ASSERT_EQ(sim.keyTimes().size(), 2u);
  EXPECT_EQ(sim.keyTimes()[1].name, "later");
  EXPECT_NEAR(sim.keyTimes()[1].time, drop.breakTime() + 0.1, 1e-8);
  // In code: a user event named like a break event is an error of finalize.
  Model m = lm.model;
  m.events.clear();
  Event ev;
  ev.name = "line.broke";
  ev.value = 1.0;
  m.events.push_back(ev);
  EXPECT_THROW(m.finalize(), std::invalid_argument);
}

TEST(LineBreaking, ABrokenLineStaysBrokenInItsStageAndInTheNextOne) {
  // Stage "drop": the fall onto the line, which breaks; 0.05 s later the run switches to stage "next",
  // which declares the same line again (intact in its file, same anchor) and a second, longer line
  // "catch". The broken line stays broken: in stage 1 after the break and, by its name, in stage 2 (its
  // "line.broke" does not fire again); the mass falls freely on the closed form until "catch" (stage 2's
  // own line, intact) stretches at 3 m below the anchor.
  const DropOntoLine drop;
  const std::string body =
      "[[stage.virtual_body]]\nname = \"mass\"\ntype = \"cartesian\"\n"
      "[[stage.body]]\nname = \"mass\"\nvirtual_body = \"mass\"\nmass = 2.0\nposition = [0.0, 9.5, 0.0]\n"
      "[[stage.line]]\nname = \"line\"\nfrom = { ground = [0.0, 10.0, 0.0] }\nto = { body = \"mass\" }\n"
      "stiffness = 2000.0\nlength = 1.0\nbreaking_strength = 150.0\n";
  const std::string cfg =
      "[simulation]\nend_time = 1.5\nstep = 1e-4\noutput_interval = 1e-3\nintegrator = \"dopri5\"\n"
      "rtol = 1e-11\natol = 1e-12\nmax_step = 2e-3\n"
      "[[stage]]\nname = \"drop\"\n" +
      body +
      "[[stage.event]]\nname = \"switch\"\ntrigger = \"after\"\nafter = \"line.broke\"\ndelay = 0.05\nnext_stage = \"next\"\n"
      "[[stage]]\nname = \"next\"\n" +
      body +
      "[[stage.line]]\nname = \"catch\"\nfrom = { ground = [0.0, 10.0, 0.0] }\nto = { body = \"mass\" }\n"
      "stiffness = 500.0\nlength = 3.0\n"
      "[[stage.event]]\nname = \"caught\"\ntrigger = \"line_stretch\"\nline = \"catch\"\n";
  const StagedModel sm = loadStagedModelString(cfg, "staged");
  const RunOutcome out = simulateStaged(sm);
  ASSERT_TRUE(out.ok) << out.reason;
  std::vector<std::string> names;
  for (const KeyTime& k : out.key_times) names.push_back(k.name);
  ASSERT_EQ(names, (std::vector<std::string>{"line.broke", "switch", "caught"}));
  const double t_b = drop.breakTime();
  EXPECT_NEAR(out.key_times[0].time, t_b, 1e-8);
  EXPECT_NEAR(out.key_times[1].time, t_b + 0.05, 1e-8);
  // Free fall from the break to 3 m below the anchor: y(t) = 7 m.
  const double tau =
      (-drop.breakSpeed() + std::sqrt(drop.breakSpeed() * drop.breakSpeed() + 2.0 * kG * (drop.y(t_b) - 7.0))) / kG;
  EXPECT_NEAR(out.key_times[2].time, t_b + tau, 1e-8);
  // The trajectory: "line" carries nothing from the break on, in both stages, though it is stretched.
  const Trajectory& tr = out.trajectory;
  const auto col = [&](const char* n) { return static_cast<std::size_t>(tr.column(n)); };
  double after = 0.0;
  for (std::size_t r = 0; r < tr.rows(); ++r) {
    const double t = tr.at(r, 0);
    if (t < t_b + 1e-9) continue;
    EXPECT_EQ(tr.at(r, col("line.tension")), 0.0) << "t = " << t;
    if (t < out.key_times[2].time) {
      EXPECT_NEAR(tr.at(r, col("mass.vy")), drop.vy(t), 1e-8) << "t = " << t;
      after = t;
    }
  }
  EXPECT_GT(after, t_b + 0.3);  // rows of stage 2 were checked
  std::printf("[ line break ] staged: broke at %.9f s (closed form %.9f), caught at %.9f s (%.9f)\n", out.key_times[0].time, t_b,
              out.key_times[2].time, t_b + tau);
}

// ---- Sling bridles (Eqs. 28-31): four unequal lines from the corners of a rigid payload to one
// confluence point fixed to the ground.
//
// Statics, solved here. All four lines taut; p = the confluence in body axes from the CoM. The line
// forces f_i = k(|p − c_i| − L_i) pull corner c_i towards p, so they all pass through p: their moment
// about the CoM is p × F with F = Σ f_i (p − c_i)/|p − c_i|. Balance with gravity: F = m g p/|p| (F
// opposes gravity and passes through the CoM). Three equations for p (Newton, finite-difference
// Jacobian); then the body's "up" in body axes is p/|p|. The yaw about the vertical through the
// confluence is neutral (any yaw is an equilibrium), so the test compares the tilt and the position.
struct Bridles {
  double mass = 800.0, k = 2.0e5, c = 2.0e3;
  Vector3d confluence{0.0, 10.0, 0.0};  // global
  std::array<Vector3d, 4> corners{Vector3d(1.1, 0.3, 0.7), Vector3d(1.1, 0.3, -0.7), Vector3d(-0.9, 0.3, 0.7),
                                  Vector3d(-0.9, 0.3, -0.7)};  // from the CoM, body axes: the CoM is off-centre
  // Four lines to one point fit together only if their lengths do (three fix the point, the fourth is
  // slack otherwise): cut them to reach a design confluence point, tilted away from above the CoM, less
  // a different pre-stretch each (the statics then share the load unevenly: indeterminate).
  Vector3d design{0.45, 3.0, -0.3};  // body axes from the CoM [m]
  std::array<double, 4> lengths{};
  Bridles() {
    const std::array<double, 4> prestretch{0.004, 0.009, 0.006, 0.012};  // [m]
    for (int i = 0; i < 4; ++i) lengths[i] = (design - corners[i]).norm() - prestretch[i];
  }

  Vector3d residual(const Vector3d& p) const {
    Vector3d F = Vector3d::Zero();
    for (int i = 0; i < 4; ++i) {
      const Vector3d d = p - corners[i];
      F += k * (d.norm() - lengths[i]) * d / d.norm();
    }
    return F - mass * kG * p / p.norm();
  }
  Vector3d solveStatics() const {
    Vector3d p(0.0, design.norm(), 0.0);  // level: the solver has to find the tilt
    for (int it = 0; it < 50; ++it) {
      const Vector3d r = residual(p);
      if (r.norm() < 1e-9 * mass * kG) break;
      Matrix3d J;
      for (int j = 0; j < 3; ++j) {
        Vector3d dp = Vector3d::Zero();
        dp[j] = 1e-7;
        J.col(j) = (residual(p + dp) - residual(p - dp)) / 2e-7;
      }
      p -= J.lu().solve(r);
    }
    return p;
  }
  double tension(const Vector3d& p, int i) const { return k * ((p - corners[i]).norm() - lengths[i]); }

  Model make() const {
    Model m;
    const int pos = addVirtualBody(m, "payload_pos", -1, VgcType::Cartesian);
    const int rot = addVirtualBody(m, "payload_rot", pos, VgcType::Euler);
    addBody(m, "payload", rot, mass, Vector3d::Zero(), Vector3d(300.0, 500.0, 400.0).asDiagonal());
    for (int i = 0; i < 4; ++i)
      m.lines.push_back(
          makePointLine("bridle_" + std::to_string(i), {rot, corners[i]}, {-1, confluence}, k, c, lengths[i], true));
    // Dashpots (k = 0, two-sided) from three body points to far anchors along X, Y and Z: they damp
    // every motion and exert nothing at rest, so they do not move the equilibrium.
    const double cd = 600.0, far = 1.0e4;
    const std::array<Vector3d, 3> pts{Vector3d(1.0, 0.0, 0.0), Vector3d(0.0, 0.0, 1.0), Vector3d(-1.0, 0.5, -0.5)};
    for (int j = 0; j < 3; ++j)
      for (int a = 0; a < 3; ++a) {
        const Vector3d anchor = confluence + far * Vector3d::Unit(a);
        m.lines.push_back(makePointLine("dashpot", {rot, pts[j]}, {-1, anchor}, 0.0, cd, far, false));
      }
    m.finalize();
    return m;
  }
};

TEST(SlingBridles, UnequalSlingsSettleAtTheStaticAttitude) {
  const Bridles br;
  const Vector3d p = br.solveStatics();
  ASSERT_LT(br.residual(p).norm(), 1e-6);
  for (int i = 0; i < 4; ++i) ASSERT_GT(br.tension(p, i), 100.0) << "the statics assume every sling taut";
  EXPECT_GT(*std::max_element(br.lengths.begin(), br.lengths.end()) - *std::min_element(br.lengths.begin(), br.lengths.end()),
            0.2);
  const Vector3d up_b = p.normalized();
  const double tilt = std::acos(up_b.y());  // between the body's Y and the vertical
  ASSERT_GT(tilt, 2.0 * M_PI / 180.0) << "unequal slings must tilt the payload";

  // Start level, the CoM below the confluence at the equilibrium distance, at rest: the payload swings
  // and bounces into its tilt.
  const Model m = br.make();
  InitialConditions ic = makeEmptyInitialConditions(m);
  ic.bodies[0].given = true;
  ic.bodies[0].position = br.confluence - Vector3d(0.0, p.norm(), 0.0);
  ic.bodies[0].has_attitude = true;
  ic.bodies[0].attitude = Matrix3d::Identity();
  SimulationSettings set;
  set.step = 1e-3;  // the stiffest mode, ω ≈ 40 rad/s: ωh = 0.04
  set.end_time = 40.0;
  Simulator sim(m, set, makeInitialState(m, ic));
  sim.run(nullptr);
  const Data& d = sim.evaluateNow();
  const Matrix3d& R = d.kin.R[1];
  const Vector3d up_sim = R.transpose() * Vector3d::UnitY();
  const double angle = std::atan2(up_sim.cross(up_b).norm(), up_sim.dot(up_b));
  const Vector3d com_expected = br.confluence - R * p;  // the yaw the run settled at, the statics' pose
  std::printf("sling statics: tilt %.6f deg; settled attitude off by %.3g rad, CoM off by %.3g m; tensions", tilt * 180.0 / M_PI,
              angle, (d.kin.p[1] - com_expected).norm());
  for (int i = 0; i < 4; ++i) std::printf(" %.2f", br.tension(p, i));
  std::printf(" N\n");
  EXPECT_LT(angle, 1e-6);
  EXPECT_LT((d.kin.p[1] - com_expected).norm(), 1e-6);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(d.forces.line_tension[i], br.tension(p, i), 1e-4 * br.tension(p, i)) << i;
  EXPECT_LT(d.kin.w[1].norm() + d.kin.v[1].norm(), 1e-6);  // at rest
}

// ---- Config: the line keys.

const char* kLineBase = R"(
[simulation]
end_time = 1.0
step = 1e-3

[[virtual_body]]
name = "mass"
type = "cartesian"

[[body]]
name = "mass"
virtual_body = "mass"
mass = 10.0
position = [0.0, 8.0, 0.0]

[[line]]
name = "line"
from = { ground = [0.0, 10.0, 0.0] }
to = { body = "mass" }
length = 2.0
)";

TEST(LineConfig, ReadsAnElongationTableAndDefaults) {
  const LoadedModel a =
      loadModelString(std::string(kLineBase) + "table = { elongation = [0.0, 0.1, 0.3], force = [0.0, 1e3, 4e3] }\n");
  const Line& l = a.model.lines[0];
  EXPECT_EQ(l.table.elongation, (std::vector<double>{0.0, 0.1, 0.3}));
  EXPECT_EQ(l.table.force, (std::vector<double>{0.0, 1e3, 4e3}));
  EXPECT_EQ(l.breaking_strength, std::numeric_limits<double>::infinity());
  const LoadedModel b = loadModelString(std::string(kLineBase) + "stiffness = 1e3\n");
  EXPECT_TRUE(b.model.lines[0].table.empty());
  EXPECT_EQ(b.model.lines[0].stiffness, 1e3);
}

TEST(LineConfig, RejectsAStiffnessWithATableAndATableWithoutTensionOnly) {
  using ::testing::HasSubstr;
  using ::testing::ThrowsMessage;
  const std::string t = "table = { elongation = [0.0, 0.1], force = [0.0, 1e3] }\n";
  EXPECT_THAT([&] { (void)loadModelString(std::string(kLineBase) + "stiffness = 1e3\n" + t, "f"); },
              ThrowsMessage<ConfigError>(HasSubstr("line[0].stiffness: expected either stiffness or table, not both")));
  EXPECT_THAT(
      [&] { (void)loadModelString(std::string(kLineBase) + "tension_only = false\n" + t, "f"); },
      ThrowsMessage<ConfigError>(HasSubstr("line[0].table: expected a load-elongation table only on a tension-only line")));
  EXPECT_THAT(
      [&] { (void)loadModelString(std::string(kLineBase) + "table = { elongation = [0.0, 0.1], force = [0.0] }\n", "f"); },
      ThrowsMessage<ConfigError>(HasSubstr("line[0].table.force: expected as many forces as elongation values (2), found 1")));
  EXPECT_THAT([&] { (void)loadModelString(std::string(kLineBase), "f"); },
              ThrowsMessage<ConfigError>(HasSubstr("line[0].stiffness: expected a positive number [N/m], found no value")));
}

}  // namespace
