// Parachutes (core/parachute.hpp): closed-form descent (terminal velocity, the tanh law with and without
// apparent mass), the Knacke inflation curve, filling constant, overshoot and reefing, the coefficient
// tables against an independent computation, apparent mass in λ (reference vs articulated vs inverse
// dynamics), conservation of momentum under the inflation thrust (Eq. 23), the work-energy balance, the
// sign of the thrust, and the [[parachute]] config section.
#include <cmath>
#include <functional>
#include <iomanip>
#include <sstream>
#include <tuple>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/config/config.hpp"
#include "core/dynamics.hpp"
#include "core/errors.hpp"
#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "core/parachute.hpp"
#include "core/run.hpp"
#include "core/simulator.hpp"
#include "tests/support/builders.hpp"
#include "tests/support/compare.hpp"

using namespace ppsim;
using ppsim::test::matricesNear;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace {

constexpr double kG = 9.80665;
constexpr double kDeg = M_PI / 180.0;

// A parachute with round numbers; each test changes what it needs.
Parachute makeParachute(int body) {
  Parachute p;
  p.name = "main";
  p.body = body;
  p.nominal_diameter = 10.0;
  p.projected_diameter = 7.0;
  p.reference_area = M_PI / 4.0 * 100.0;
  p.drag_area = 50.0;
  p.fill_time = 1.0;
  return p;
}

// A point-mass canopy (its own payload) on a cartesian root in air of constant density.
Model makePointCanopy(double mass, double rho, const Parachute& p, const Vector3d& gravity) {
  Model m;
  const int vb = test::addVirtualBody(m, "drop", -1, VgcType::Cartesian);
  const int b = test::addBody(m, "canopy", vb, mass, Vector3d::Zero(), Matrix3d::Zero());
  m.atmosphere.kind = Atmosphere::Kind::Constant;
  m.atmosphere.constant.density = rho;
  m.gravity = gravity;
  m.gravity_model.uniform = gravity;
  Parachute pc = p;
  pc.body = b;
  m.parachutes.push_back(pc);
  m.finalize();
  return m;
}

State makeState(const Model& m, const Vector3d& position, const Vector3d& velocity, double t = 0.0) {
  State s(m);
  s.t = t;
  s.q.head<3>() = position;
  s.qd.head<3>() = velocity;
  return s;
}

// ρ V of the full canopy: the hemisphere on the projected diameter, (π/12) D_p³ (parachute.hpp).
std::string fmt(double v) {
  std::ostringstream os;
  os << std::setprecision(3) << v;
  return os.str();
}

double fullAirMass(const Parachute& p, double rho) { return rho * M_PI / 12.0 * std::pow(p.projected_diameter, 3); }

// Linear interpolation in a table written in degrees, for the independent computation.
double lerpDeg(const std::vector<std::pair<double, double>>& rows, double alpha_deg) {
  if (alpha_deg <= rows.front().first) return rows.front().second;
  for (std::size_t i = 1; i < rows.size(); ++i)
    if (alpha_deg <= rows[i].first) {
      const double w = (alpha_deg - rows[i - 1].first) / (rows[i].first - rows[i - 1].first);
      return rows[i - 1].second + w * (rows[i].second - rows[i - 1].second);
    }
  return rows.back().second;
}
CoefficientTable makeTable(const std::vector<std::pair<double, double>>& rows) {
  CoefficientTable t;
  for (const auto& [a, v] : rows) {
    t.alpha.push_back(a * kDeg);
    t.value.push_back(v);
  }
  return t;
}

void evaluateForces(const Model& m, Data& d, const State& s) {
  computeKinematics_BaseToTip(m, d, s);
  updateBodyProperties(m, d, s);
  computeForces(m, d, s);
}

// ---------------------------------------------------------------------------------------------------
// Closed-form descent
// ---------------------------------------------------------------------------------------------------

TEST(ParachuteDescent, FallFromRestFollowsTheTanhLawWithAndWithoutApparentMass) {
  // (m + m_a) v̇ = m g − ½ ρ C_D S v² for an open canopy in uniform air (the apparent mass is constant):
  // v(t) = v_t tanh(g' t / v_t), v_t = sqrt(2 m g / (ρ C_D S)), g' = g m / (m + m_a).
  const double m = 100.0, rho = 1.2;
  for (double k : {0.0, 1.0}) {
    Parachute p = makeParachute(0);
    p.initial_phase = CanopyPhase::Inflated;
    p.projected_diameter = 5.0;
    p.added_mass_axial = k;
    const Model model = makePointCanopy(m, rho, p, Vector3d(0.0, -kG, 0.0));
    const double vt = std::sqrt(2.0 * m * kG / (rho * p.drag_area));
    const double ma = k * fullAirMass(p, rho);
    const double g_eff = kG * m / (m + ma);
    SimulationSettings set;
    set.step = 1e-3;
    set.end_time = 10.0;
    Simulator sim(model, set, makeState(model, Vector3d(0.0, 2000.0, 0.0), Vector3d::Zero()));
    double worst = 0.0, differs = 0.0;
    test::runSteps(sim, 10000, 100, [&](Simulator& s, long) {
      const double t = s.state().t;
      const double v = vt * std::tanh(g_eff * t / vt);
      worst = std::max(worst, std::abs(-s.state().qd[1] - v));
      differs = std::max(differs, std::abs(v - vt * std::tanh(kG * t / vt)));
    });
    ::testing::Test::RecordProperty(k > 0.0 ? "tanh_error_with_apparent_mass" : "tanh_error", fmt(worst));
    EXPECT_LT(worst, 1e-8) << "k_A = " << k;  // RK4 at h = 1e-3 on a smooth 1-D ODE, time constant ≥ 0.58 s
    EXPECT_NEAR(-sim.state().qd[1], vt, 1e-6 * vt) << "terminal velocity, k_A = " << k;  // tanh(≥ 12.3) = 1
    if (k > 0.0) {
      EXPECT_GT(differs, 0.3) << "the apparent mass (" << ma << " kg) must change the transient";
    }
  }
}

TEST(ParachuteDescent, TerminalVelocityOfAPayloadUnderACanopyOnARiser) {
  // Payload (with its own drag) on a cartesian root, canopy on a stiff riser: at terminal speed the weight
  // of both equals the drag of both, v_t = sqrt(2 (m_p + m_c) g / (ρ (C_D S_c + C_D S_p))).
  const LoadedModel lm = loadModelString(R"(
[simulation]
end_time = 12.0
step = 1e-3
[environment]
atmosphere = "constant"
density = 1.0
[[virtual_body]]
name = "payload"
type = "cartesian"
[[virtual_body]]
name = "riser"
parent = "payload"
type = "cable"
lock = ["gamma", "theta"]
q = [0.0, 10.0, 0.0]
[[body]]
name = "payload"
virtual_body = "payload"
mass = 90.0
position = [0.0, 3000.0, 0.0]
drag_area = 0.5
[[body]]
name = "canopy"
virtual_body = "riser"
mass = 10.0
[[line]]
name = "riser"
along = "riser"
stiffness = 1e5
damping = 2e3
length = 10.0
[[parachute]]
name = "main"
body = "canopy"
nominal_diameter = 8.0
drag_area = 40.0
initial_phase = "inflated"
added_mass_axial = 0.8
added_mass_normal = 0.4
)");
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  sim.run(nullptr);
  const double vt = std::sqrt(2.0 * 100.0 * kG / (1.0 * 40.5));
  RecordProperty("terminal_speed_relative_error", fmt(std::abs(-sim.state().qd[1] / vt - 1.0)));
  EXPECT_NEAR(-sim.state().qd[1], vt, 1e-6 * vt);
  EXPECT_NEAR(-sim.state().qd[4], 0.0, 1e-6);  // the riser has settled
}

// ---------------------------------------------------------------------------------------------------
// Inflation law, filling constant, overshoot, reefing
// ---------------------------------------------------------------------------------------------------

TEST(Inflation, DragAreaFollowsKnackesPowerLaw) {
  Parachute p = makeParachute(0);
  p.start_drag_area = 2.0;
  p.fill_time = 0.8;
  p.fill_exponent = 2.5;
  const Model m = makePointCanopy(50.0, 1.0, p, Vector3d::Zero());
  Data d(m);
  State s = makeState(m, Vector3d(0.0, 500.0, 0.0), Vector3d(0.0, -30.0, 0.0), 1.7);
  EXPECT_EQ(findCanopyPhase(m, s, 0), CanopyPhase::Packed);
  EXPECT_EQ(findDragArea(m, s, 0), 0.0);
  EXPECT_EQ(findCanopyRadius(m, s, 0), 0.0);
  EXPECT_TRUE(std::isnan(findInflationCompleteTime(m, s, 0)));
  computeKinematics_BaseToTip(m, d, s);
  ASSERT_TRUE(startInflation(m, d, s, 0));
  EXPECT_FALSE(startInflation(m, d, s, 0));  // only a packed canopy starts
  EXPECT_DOUBLE_EQ(findInflationCompleteTime(m, s, 0), 1.7 + 0.8);
  const double t0 = 1.7, tf = 0.8, a0 = 2.0, a1 = 50.0, j = 2.5;
  for (double tau : {0.0, 0.1, 0.37, 0.5, 0.9, 0.999, 1.0001, 1.3, 4.0}) {
    s.t = t0 + tau * tf;
    const double expected = tau < 1.0 ? a0 + (a1 - a0) * std::pow(tau, j) : a1;
    EXPECT_NEAR(findDragArea(m, s, 0), expected, 1e-12 * a1) << "tau = " << tau;
    EXPECT_EQ(findCanopyPhase(m, s, 0), tau < 1.0 ? CanopyPhase::Inflating : CanopyPhase::Inflated) << tau;
    EXPECT_NEAR(findCanopyRadius(m, s, 0), 0.5 * p.projected_diameter * std::sqrt(expected / a1), 1e-12);
    // The rate against a central difference of A(t) (inside the filling, away from its ends).
    if (tau > 0.05 && tau < 0.95) {
      const CanopyState c = findCanopyState(m, s, 0);
      const double h = 1e-6;
      const double fd = (findCanopyInflation(m.parachutes[0], c, s.t + h).drag_area -
                         findCanopyInflation(m.parachutes[0], c, s.t - h).drag_area) /
                        (2.0 * h);
      EXPECT_NEAR(findCanopyInflation(m.parachutes[0], c, s.t).rate, fd, 1e-6 * std::abs(fd)) << tau;
    }
  }
}

TEST(Inflation, FillTimeFromTheFillingConstantUsesTheAirspeedAtStart) {
  // t_f = n D0 / v with v = |v − w| at the centre of pressure when inflation starts.
  Parachute p = makeParachute(0);
  p.fill_time = 0.0;
  p.fill_constant = 8.0;
  p.nominal_diameter = 10.0;
  struct Case {
    Vector3d velocity, wind;
    double airspeed;
  };
  for (const Case& c : {Case{{24.0, -32.0, 0.0}, {0.0, 0.0, 0.0}, 40.0}, Case{{24.0, -32.0, 0.0}, {24.0, 0.0, 0.0}, 32.0},
                        Case{{0.0, -10.0, 0.0}, {0.0, 0.0, 7.5}, 12.5}}) {
    Model m = makePointCanopy(50.0, 1.0, p, Vector3d::Zero());
    m.wind.constant = c.wind;
    Data d(m);
    State s = makeState(m, Vector3d(0.0, 500.0, 0.0), c.velocity, 0.25);
    computeKinematics_BaseToTip(m, d, s);
    ASSERT_TRUE(startInflation(m, d, s, 0));
    const CanopyState cs = findCanopyState(m, s, 0);
    EXPECT_NEAR(cs.start_airspeed, c.airspeed, 1e-12);
    EXPECT_NEAR(cs.fill_time, 8.0 * 10.0 / c.airspeed, 1e-12);
    EXPECT_NEAR(findInflationCompleteTime(m, s, 0), 0.25 + 80.0 / c.airspeed, 1e-12);
  }
  // At zero airspeed t_f is undefined: a SimulationError, not an infinite filling time.
  const Model m = makePointCanopy(50.0, 1.0, p, Vector3d::Zero());
  Data d(m);
  State s = makeState(m, Vector3d(0.0, 500.0, 0.0), Vector3d::Zero());
  computeKinematics_BaseToTip(m, d, s);
  EXPECT_THAT([&] { startInflation(m, d, s, 0); }, ThrowsMessage<SimulationError>(HasSubstr("parachute 'main'")));
}

TEST(Inflation, OvershootPeaksAtTheEndOfFillingAndDecays) {
  Parachute p = makeParachute(0);
  p.start_drag_area = 0.0;
  p.fill_time = 0.5;
  p.fill_exponent = 2.0;
  p.overshoot = 0.2;
  p.overshoot_decay = 0.3;
  const Model m = makePointCanopy(50.0, 1.0, p, Vector3d::Zero());
  Data d(m);
  State s = makeState(m, Vector3d(0.0, 500.0, 0.0), Vector3d(0.0, -30.0, 0.0));
  computeKinematics_BaseToTip(m, d, s);
  ASSERT_TRUE(startInflation(m, d, s, 0));
  const double peak = 50.0 * 1.2;
  s.t = 0.25;
  EXPECT_NEAR(findDragArea(m, s, 0), peak * 0.25, 1e-12);
  s.t = 0.5;
  EXPECT_NEAR(findDragArea(m, s, 0), peak, 1e-12);
  s.t = 0.5 - 1e-9;
  EXPECT_NEAR(findDragArea(m, s, 0), peak, 1e-6);  // continuous at the peak
  s.t = 0.5 + 0.3;
  EXPECT_NEAR(findDragArea(m, s, 0), 50.0 + 10.0 / std::exp(1.0), 1e-12);
  EXPECT_EQ(findCanopyPhase(m, s, 0), CanopyPhase::Inflated);
  s.t = 0.5 + 30.0;
  EXPECT_NEAR(findDragArea(m, s, 0), 50.0, 1e-9);
}

TEST(Reefing, StagesDisreefAtTheirTimersAndFillToFull) {
  // Packed until 1 s; reefed stage 1 (5 m²) filled in its own 0.5 s, disreefed at 1 + 3 s; stage 2
  // (20 m²) filled in the parachute's 1 s, disreefed at 1 + 6 s; then full (100 m²) in 1 s. j = 2.
  Parachute p = makeParachute(0);
  p.drag_area = 100.0;
  p.fill_time = 1.0;
  p.fill_exponent = 2.0;
  p.inflation_start = 1.0;
  p.reef = {ReefStage{5.0, 3.0, 0.5, 0.0}, ReefStage{20.0, 6.0, 0.0, 0.0}};
  const Model m = makePointCanopy(100.0, 1.2, p, Vector3d(0.0, -kG, 0.0));
  struct Piece {
    double from, to;
    CanopyPhase phase;
    std::function<double(double)> area;
  };
  const std::vector<Piece> timeline{
      {0.0, 1.0, CanopyPhase::Packed, [](double) { return 0.0; }},
      {1.0, 1.5, CanopyPhase::Inflating, [](double t) { return 5.0 * std::pow((t - 1.0) / 0.5, 2); }},
      {1.5, 4.0, CanopyPhase::Reefed, [](double) { return 5.0; }},
      {4.0, 5.0, CanopyPhase::Inflating, [](double t) { return 5.0 + 15.0 * std::pow(t - 4.0, 2); }},
      {5.0, 7.0, CanopyPhase::Reefed, [](double) { return 20.0; }},
      {7.0, 8.0, CanopyPhase::Inflating, [](double t) { return 20.0 + 80.0 * std::pow(t - 7.0, 2); }},
      {8.0, 1e9, CanopyPhase::Inflated, [](double) { return 100.0; }},
  };
  SimulationSettings set;
  set.step = 1e-3;
  set.end_time = 9.0;
  Simulator sim(m, set, makeState(m, Vector3d(0.0, 2000.0, 0.0), Vector3d(0.0, -5.0, 0.0)));
  int checked = 0;
  test::runSteps(sim, 9000, 7, [&](Simulator& sm, long) {
    const State& s = sm.state();
    for (const Piece& pc : timeline)
      if (s.t > pc.from + 1e-6 && s.t < pc.to - 1e-6) {
        EXPECT_EQ(findCanopyPhase(m, s, 0), pc.phase) << "t = " << s.t;
        EXPECT_NEAR(findDragArea(m, s, 0), pc.area(s.t), 1e-9) << "t = " << s.t;
        ++checked;
      }
    if (s.t > 1.0 + 1e-6 && s.t < 7.0 - 1e-6) {
      EXPECT_NEAR(findInflationCompleteTime(m, s, 0), 8.0, 1e-12) << s.t;
    }
  });
  EXPECT_GT(checked, 1200);
  const CanopyState c = findCanopyState(m, sim.state(), 0);
  EXPECT_EQ(c.segment, 2);
  EXPECT_DOUBLE_EQ(c.inflation_start, 1.0);
  EXPECT_DOUBLE_EQ(c.fill_start, 7.0);  // the scheduled instant, on a step boundary
  EXPECT_DOUBLE_EQ(c.fill_from, 20.0);
  EXPECT_EQ(c.phase, CanopyPhase::Inflated);
  // No stage left: disreef does nothing.
  State s = sim.state();
  Data d(m);
  computeKinematics_BaseToTip(m, d, s);
  EXPECT_FALSE(disreef(m, d, s, 0));
}

TEST(Reefing, DisreefCalledDirectlyStartsFromTheCurrentDragArea) {
  // An event may disreef before the reefed filling has ended: the next segment starts from A(t_d).
  Parachute p = makeParachute(0);
  p.drag_area = 100.0;
  p.fill_time = 2.0;
  p.reef = {ReefStage{10.0, 50.0, 1.0, 0.0}};
  const Model m = makePointCanopy(100.0, 1.2, p, Vector3d::Zero());
  Data d(m);
  State s = makeState(m, Vector3d(0.0, 500.0, 0.0), Vector3d(0.0, -20.0, 0.0));
  computeKinematics_BaseToTip(m, d, s);
  EXPECT_FALSE(disreef(m, d, s, 0));  // packed
  ASSERT_TRUE(startInflation(m, d, s, 0));
  s.t = 0.4;  // 40 % into the reefed filling, j = 1: A = 4 m²
  ASSERT_TRUE(disreef(m, d, s, 0));
  s.t = 0.4 + 0.5;
  EXPECT_NEAR(findDragArea(m, s, 0), 4.0 + (100.0 - 4.0) * 0.25, 1e-12);
  EXPECT_NEAR(findInflationCompleteTime(m, s, 0), 2.4, 1e-12);
}

// ---------------------------------------------------------------------------------------------------
// Aerodynamic coefficients
// ---------------------------------------------------------------------------------------------------

struct TiltedCanopy {
  Model m;
  int rot = -1;
};

// A rigid canopy on an euler VGC over a cartesian root; the canopy axis is the body's +Y.
TiltedCanopy makeTiltedCanopy(const Parachute& p, const Vector3d& com, const Vector3d& cp_from_com) {
  TiltedCanopy tc;
  Model& m = tc.m;
  const int tr = test::addVirtualBody(m, "translation", -1, VgcType::Cartesian);
  tc.rot = test::addVirtualBody(m, "rotation", tr, VgcType::Euler);
  const int b = test::addBody(m, "canopy", tc.rot, 5.0, com, Vector3d(2.0, 3.0, 2.0).asDiagonal());
  m.atmosphere.kind = Atmosphere::Kind::Constant;
  m.atmosphere.constant.density = 0.9;
  m.gravity = Vector3d::Zero();
  m.gravity_model.uniform = Vector3d::Zero();
  Parachute pc = p;
  pc.body = b;
  pc.center_of_pressure = com + cp_from_com;
  m.parachutes.push_back(pc);
  m.finalize();
  return tc;
}

const std::vector<std::pair<double, double>> kCA{{0.0, 0.8}, {10.0, 0.75}, {30.0, 0.6}, {90.0, 0.2}, {180.0, -0.3}};
const std::vector<std::pair<double, double>> kCN{{0.0, 0.0}, {10.0, 0.05}, {30.0, 0.12}, {90.0, 0.3}, {180.0, 0.0}};
const std::vector<std::pair<double, double>> kCm{{0.0, 0.0}, {15.0, -0.04}, {40.0, -0.08}, {180.0, 0.0}};

TEST(ParachuteAerodynamics, ForceAndMomentEqualAnIndependentComputation) {
  // The canopy pitched by θ about Z with the air coming from below (v_r = (0, −V, 0)): e = (−sin θ, cos θ, 0),
  // u = (0, 1, 0), so α = θ, the normal direction is (cos θ, sin θ, 0) and n × e = +Z. Expected
  // F = q S0 s (C_A(θ) e + C_N(θ) n) at the CP, M = q S0 D0 s C_m(θ) Z, with the tables interpolated here.
  Parachute p = makeParachute(0);
  p.axial = makeTable(kCA);
  p.normal = makeTable(kCN);
  p.moment = makeTable(kCm);
  p.drag_area = 0.8 * p.reference_area;
  p.fill_time = 2.0;
  const Vector3d com(0.1, 0.5, -0.2), cp(0.0, 1.0, 0.3);
  TiltedCanopy tc = makeTiltedCanopy(p, com, cp);
  const Model& m = tc.m;
  const double V = 30.0, rho = 0.9;
  const double q = 0.5 * rho * V * V;
  for (bool inflating : {false, true}) {
    for (double theta_deg : {0.0, 5.0, 12.5, 30.0, 60.0, 100.0, 135.0, 175.0}) {
      const double th = theta_deg * kDeg;
      Model mm = m;
      mm.wind.constant = Vector3d(0.0, 0.5 * V, 0.0);  // half the airspeed from the wind
      if (!inflating) mm.parachutes[0].initial_phase = CanopyPhase::Inflated;
      Data d(mm);
      State s(mm);
      s.q.head<3>() = Vector3d(0.0, 800.0, 0.0);
      s.qd.head<3>() = Vector3d(0.0, -0.5 * V, 0.0);
      s.q.segment<3>(3) = Vector3d(0.0, 0.0, th);
      double scale = 1.0;
      if (inflating) {
        computeKinematics_BaseToTip(mm, d, s);
        ASSERT_TRUE(startInflation(mm, d, s, 0));
        s.t = 0.6;  // τ = 0.3, j = 1
        scale = 0.3;
      }
      evaluateForces(mm, d, s);
      const Vector3d e(-std::sin(th), std::cos(th), 0.0), n(std::cos(th), std::sin(th), 0.0);
      const double qs = q * p.reference_area * scale;
      const double cn = theta_deg == 0.0 ? 0.0 : lerpDeg(kCN, theta_deg);  // n undefined at α = 0
      const double cm = theta_deg == 0.0 ? 0.0 : lerpDeg(kCm, theta_deg);
      const Vector3d F = qs * (lerpDeg(kCA, theta_deg) * e + cn * n);
      const Vector3d M = qs * p.nominal_diameter * cm * Vector3d::UnitZ();
      const Vector3d r_cp = rotZ(th) * (com + cp);  // the virtual body's origin is the translation's
      Vector6d expected;
      expected << r_cp.cross(F) + M, F;
      EXPECT_TRUE(matricesNear(d.forces.wrench[tc.rot], expected, 1e-12))
          << "theta = " << theta_deg << (inflating ? " inflating" : "");
      EXPECT_NEAR(d.forces.power_nc, F.dot(Vector3d(0.0, -0.5 * V, 0.0)), 1e-9 * F.norm() * V);
    }
  }
}

TEST(ParachuteAerodynamics, WithoutTablesTheForceIsDragAlongTheAirflow) {
  // F = q A u whatever the attitude: the same as C_A = C_D cos α, C_N = C_D sin α.
  Parachute p = makeParachute(0);
  p.initial_phase = CanopyPhase::Inflated;
  TiltedCanopy plain = makeTiltedCanopy(p, Vector3d::Zero(), Vector3d(0.0, 0.7, 0.0));
  Parachute pt = p;
  std::vector<std::pair<double, double>> ca, cn;
  for (int a = 0; a <= 180; a += 1) {
    ca.emplace_back(a, 50.0 / p.reference_area * std::cos(a * kDeg));
    cn.emplace_back(a, 50.0 / p.reference_area * std::sin(a * kDeg));
  }
  pt.axial = makeTable(ca);
  pt.normal = makeTable(cn);
  TiltedCanopy tabled = makeTiltedCanopy(pt, Vector3d::Zero(), Vector3d(0.0, 0.7, 0.0));
  for (double th_deg : {3.0, 40.0, 120.0}) {
    State s(plain.m);
    s.q.head<3>() = Vector3d(0.0, 800.0, 0.0);
    s.qd.head<3>() = Vector3d(4.0, -25.0, 3.0);
    s.q.segment<3>(3) = Vector3d(0.0, 0.0, th_deg * kDeg);  // α is not a table node here
    Data d1(plain.m), d2(tabled.m);
    evaluateForces(plain.m, d1, s);
    evaluateForces(tabled.m, d2, s);
    const Vector3d v = s.qd.head<3>();
    const Vector3d drag = -0.5 * 0.9 * v.norm() * 50.0 * v;
    EXPECT_TRUE(matricesNear(d1.forces.wrench[plain.rot].tail<3>(), drag, 1e-12));
    // Linear interpolation of cos and sin at 1° spacing: within (1°)²/8 relative.
    EXPECT_TRUE(matricesNear(d2.forces.wrench[tabled.rot].tail<3>(), drag, 5e-5)) << th_deg;
  }
}

TEST(ParachuteAerodynamics, PitchDampingOpposesTheCrossAxisRateOnly) {
  // α = 0, CP at the origin: M = q S0 D0 C_mq (D0 / 2V) ω⊥, ω⊥ = ω − (ω·e) e; the spin about e is free.
  Parachute p = makeParachute(0);
  p.initial_phase = CanopyPhase::Inflated;
  p.cmq = -0.6;
  TiltedCanopy tc = makeTiltedCanopy(p, Vector3d::Zero(), Vector3d::Zero());
  const double V = 20.0, q = 0.5 * 0.9 * V * V;
  State s(tc.m);
  s.q.head<3>() = Vector3d(0.0, 800.0, 0.0);
  s.qd.head<3>() = Vector3d(0.0, -V, 0.0);
  s.qd.segment<3>(3) = Vector3d(0.3, 2.0, -0.5);  // at zero angles: ω = (γ̇, φ̇, ϑ̇)
  Data d(tc.m);
  evaluateForces(tc.m, d, s);
  const Vector3d M =
      q * p.reference_area * p.nominal_diameter * p.cmq * p.nominal_diameter / (2.0 * V) * Vector3d(0.3, 0.0, -0.5);
  EXPECT_TRUE(matricesNear(d.forces.wrench[tc.rot].head<3>(), M, 1e-12));
  EXPECT_LT(d.forces.wrench[tc.rot].head<3>().dot(Vector3d(0.3, 2.0, -0.5)), 0.0);  // it takes energy out
}

// ---------------------------------------------------------------------------------------------------
// Apparent mass and the inflation thrust
// ---------------------------------------------------------------------------------------------------

TEST(ApparentMass, EntersLambdaAndTheSolversAgree) {
  Parachute p = makeParachute(0);
  p.axis = Vector3d(0.2, 1.0, 0.1);
  p.projected_diameter = 6.0;
  p.added_mass_axial = 0.9;
  p.added_mass_normal = 0.4;
  p.axial = makeTable(kCA);
  p.normal = makeTable(kCN);
  p.moment = makeTable(kCm);
  p.cmq = -0.3;
  p.fill_exponent = 2.0;
  const Vector3d com(0.3, 0.8, -0.2);
  TiltedCanopy with = makeTiltedCanopy(p, com, Vector3d(0.0, 0.5, 0.0));
  p.added_mass_axial = p.added_mass_normal = 0.0;
  TiltedCanopy without = makeTiltedCanopy(p, com, Vector3d(0.0, 0.5, 0.0));
  with.m.wind.constant = without.m.wind.constant = Vector3d(3.0, 0.0, -1.0);
  const Vector3d angles(0.3, -0.4, 0.5);
  for (double t : {0.0, 0.4, 0.8}) {  // inflating from t = 0, t_f = 1 s
    State s(with.m);
    s.q.head<3>() = Vector3d(5.0, 600.0, -2.0);
    s.qd.head<3>() = Vector3d(6.0, -25.0, 2.0);
    s.q.segment<3>(3) = angles;
    s.qd.segment<3>(3) = Vector3d(0.4, -0.7, 0.3);
    State s0 = s;
    Data d(with.m), d0(without.m);
    computeKinematics_BaseToTip(with.m, d, s);
    ASSERT_TRUE(startInflation(with.m, d, s, 0));
    ASSERT_TRUE(startInflation(without.m, d, s0, 0));
    s.t = s0.t = t;
    // (a) λ with the canopy's apparent mass minus λ without: on the translation block it is M_a itself.
    for (auto [model, data, st] : {std::tuple{&with.m, &d, &s}, std::tuple{&without.m, &d0, &s0}}) {
      evaluate(*model, *data, *st, Solver::Reference);
    }
    const double phi = t * t;  // j = 2, from 0
    const double rv = fullAirMass(with.m.parachutes[0], 0.9) * std::pow(phi, 1.5);
    const Vector3d e = with.m.parachutes[0].axis;
    const Matrix3d Mb = 0.4 * rv * Matrix3d::Identity() + (0.9 - 0.4) * rv * e * e.transpose();
    const Matrix3d R = rotationFromEulerVgc(angles);
    const Matrix3d dl = d.dyn.lambda.topLeftCorner<3, 3>() - d0.dyn.lambda.topLeftCorner<3, 3>();
    EXPECT_TRUE(matricesNear(dl, R * Mb * R.transpose(), 1e-12)) << "t = " << t;
    if (t > 0.0) {
      EXPECT_GT(dl.norm(), 1.0);
    }
    // (b) the reference and articulated solutions agree, thrust and aerodynamics included.
    const Eigen::VectorXd qdd_ref = d.dyn.qdd;
    evaluate(with.m, d, s, Solver::Articulated);
    EXPECT_TRUE(matricesNear(d.dyn.qdd, qdd_ref, test::kRoundoff)) << "t = " << t;
    // (c) λ column by column from the inverse dynamics: λ e_k = ID(e_k) − ID(0).
    const Eigen::VectorXd id0 = computeInverseDynamics(with.m, d, Eigen::VectorXd::Zero(6));
    Eigen::MatrixXd lambda_id(6, 6);
    for (int k = 0; k < 6; ++k) lambda_id.col(k) = computeInverseDynamics(with.m, d, Eigen::VectorXd::Unit(6, k)) - id0;
    evaluate(with.m, d, s, Solver::Reference);
    EXPECT_TRUE(matricesNear(lambda_id, d.dyn.lambda, test::kRoundoff)) << "t = " << t;
    EXPECT_TRUE(matricesNear(id0, -d.dyn.mu, test::kRoundoff)) << "t = " << t;
  }
}

TEST(ApparentMass, MomentumOfCanopyAndCarriedAirIsConservedWhileItGrows) {
  // No gravity, no aerodynamic force (zero coefficient tables): only the inflation thrust −Ṁ_a v acts, so
  // (m I + M_a(t)) v(t) stays m v(0) while M_a grows from 0 to about twice the canopy's mass. Without the
  // thrust v would stay v(0) and the momentum would triple. Checked while the canopy fills (to 0.99 t_f):
  // the thrust stops abruptly at the end of filling, which a fixed step integrates only to O(h) unless
  // the step ends there (the events will locate it with findInflationCompleteTime).
  Parachute p = makeParachute(0);
  p.projected_diameter = 4.0;
  p.added_mass_axial = 1.0;
  p.added_mass_normal = 0.5;
  p.axial = makeTable({{0.0, 0.0}});
  p.fill_time = 1.0;
  p.fill_exponent = 2.0;
  p.inflation_start = 0.0;
  const double m = 10.0, rho = 1.2;
  const Model model = makePointCanopy(m, rho, p, Vector3d::Zero());
  const Vector3d v0(3.0, -20.0, 1.0);
  SimulationSettings set;
  set.step = 1e-3;
  set.end_time = 0.99;
  Simulator sim(model, set, makeState(model, Vector3d(0.0, 1000.0, 0.0), v0));
  const double e0 = sim.totalEnergy();
  double worst = 0.0, worst_energy = 0.0;
  test::runSteps(sim, 990, 10, [&](Simulator& s, long) {
    const Data& d = s.evaluateNow();
    const double t = s.state().t;
    const double phi = t * t;
    const double rv = fullAirMass(p, rho) * std::pow(phi, 1.5);
    const Matrix3d Ma = Vector3d(0.5 * rv, rv, 0.5 * rv).asDiagonal();  // axis Y, R = I
    EXPECT_TRUE(matricesNear(d.body.added_mass[0], Ma, 1e-12)) << t;
    const Vector3d v = s.state().qd.head<3>();
    worst = std::max(worst, ((m * Matrix3d::Identity() + Ma) * v - m * v0).norm() / (m * v0.norm()));
    worst_energy = std::max(worst_energy, std::abs(s.totalEnergy() - s.nonconservativeWork() - e0) / e0);
  });
  RecordProperty("momentum_error", fmt(worst));
  RecordProperty("energy_error", fmt(worst_energy));
  EXPECT_LT(worst, 1e-9);
  const Vector3d v = sim.state().qd.head<3>();
  const double ma = fullAirMass(p, rho) * std::pow(0.99, 3.0);         // φ^(3/2), φ = 0.99²
  EXPECT_NEAR(v.y(), m * v0.y() / (m + ma), 1e-8 * std::abs(v0.y()));  // about a third of v0
  EXPECT_NEAR(v.x(), m * v0.x() / (m + 0.5 * ma), 1e-8 * std::abs(v0.x()));
  // Work-energy: E_kin − W_nc = E(0); the capture of air at rest is inelastic, E_kin falls.
  EXPECT_LT(worst_energy, 1e-9);
  EXPECT_LT(sim.totalEnergy(), 0.5 * e0);
}

TEST(ApparentMass, WorkEnergyBalanceWithGravityDragAndWind) {
  // A translating canopy inflating with overshoot in a wind, under gravity and drag: E − W_nc = E(0),
  // (a) while it fills (from its start at t = 0 to just before the end of filling) and (b) while the
  // overshoot decays (a state whose filling ended before t = 0). E(0) is taken after the start: the
  // apparent mass of start_drag_area appears at the start without an impulse (parachute.hpp).
  Parachute p = makeParachute(0);
  p.projected_diameter = 6.0;
  p.added_mass_axial = 1.1;
  p.added_mass_normal = 0.6;
  p.fill_time = 0.7;
  p.fill_exponent = 1.5;
  p.overshoot = 0.15;
  p.overshoot_decay = 0.2;
  p.start_drag_area = 1.0;
  p.inflation_start = 0.0;
  Model model = makePointCanopy(300.0, 1.1, p, Vector3d(0.0, -kG, 0.0));
  model.wind.constant = Vector3d(5.0, 0.0, -2.0);
  for (int part = 0; part < 2; ++part) {
    SimulationSettings set;
    set.step = 5e-4;
    set.end_time = part == 0 ? 0.69 : 2.0;
    State s0 = makeState(model, Vector3d(0.0, 3000.0, 0.0), Vector3d(15.0, -5.0, 0.0));
    if (part == 1) s0.discrete.canopies[0] = CanopyState{CanopyPhase::Inflated, -0.8, 10.0, 0, -0.8, 0.7, 1.0};
    Simulator sim(model, set, s0);
    const double e0 = sim.totalEnergy();
    double worst = 0.0;
    test::runSteps(sim, std::lround(set.end_time / set.step), 20, [&](Simulator& s, long) {
      worst = std::max(worst, std::abs(s.totalEnergy() - s.nonconservativeWork() - e0));
    });
    RecordProperty("energy_error_part" + std::to_string(part), fmt(worst / e0));
    EXPECT_LT(worst, 1e-9 * e0) << "part " << part;
    EXPECT_LT(sim.nonconservativeWork(), -1e4) << "part " << part;  // drag and the capture took energy out
    const double a = findDragArea(model, sim.state(), 0);
    if (part == 0) {  // it did fill
      EXPECT_GT(a, 40.0);
    }
    if (part == 1) {  // and the overshoot decayed
      EXPECT_NEAR(a, 50.0, 0.15 * 49.0 * std::exp(-10.0) + 1e-9);
    }
  }
}

TEST(InflationThrust, OpposesTheAirspeedWithTheSizeOfTheMassRate) {
  // −Ṁ_a v_r: a canopy falling in still air is pushed up by ṁ_A |v|; one at rest in a wind is pushed
  // downwind by ṁ_N |w| (the air it captures is stopped); nothing while packed or once fully open.
  Parachute p = makeParachute(0);
  p.projected_diameter = 6.0;
  p.added_mass_axial = 1.0;
  p.added_mass_normal = 0.5;
  p.axial = makeTable({{0.0, 0.0}});  // no aerodynamic force: the wrench is the thrust alone
  p.fill_time = 1.0;
  p.fill_exponent = 2.0;
  const double rho = 1.2;
  const double mdot_A = fullAirMass(p, rho) * 1.5 * 0.5 * (2.0 * 0.5);  // ρV 1.5 φ^½ φ̇ at τ = 0.5: φ = ¼, φ̇ = 1
  struct Case {
    Vector3d velocity, wind, expected;
  };
  for (const Case& c : {Case{{0.0, -30.0, 0.0}, Vector3d::Zero(), {0.0, 30.0 * mdot_A, 0.0}},
                        Case{Vector3d::Zero(), {8.0, 0.0, 0.0}, {8.0 * 0.5 * mdot_A, 0.0, 0.0}},
                        Case{{0.0, -30.0, 0.0}, {0.0, -30.0, 0.0}, Vector3d::Zero()}}) {
    Model m = makePointCanopy(20.0, rho, p, Vector3d::Zero());
    m.wind.constant = c.wind;
    Data d(m);
    State s = makeState(m, Vector3d(0.0, 500.0, 0.0), c.velocity);
    computeKinematics_BaseToTip(m, d, s);
    ASSERT_TRUE(startInflation(m, d, s, 0));  // t_f given: also at zero airspeed
    s.t = 0.5;
    evaluateForces(m, d, s);
    EXPECT_TRUE(matricesNear(d.forces.wrench[0].tail<3>(), c.expected, 1e-12)) << c.velocity.transpose();
    if (c.expected.norm() > 0.0) {
      EXPECT_LT(d.forces.wrench[0].tail<3>().dot(c.velocity - c.wind), 1e-12);
    }
    s.t = 1.5;  // open: no rate, no thrust
    evaluateForces(m, d, s);
    EXPECT_EQ(d.forces.wrench[0].tail<3>().norm(), 0.0);
  }
  const Model m = makePointCanopy(20.0, rho, p, Vector3d::Zero());
  Data d(m);
  const State s = makeState(m, Vector3d(0.0, 500.0, 0.0), Vector3d(0.0, -30.0, 0.0));
  evaluateForces(m, d, s);  // packed
  EXPECT_EQ(d.forces.wrench[0].norm(), 0.0);
  EXPECT_EQ(d.body.added_mass[0].norm(), 0.0);
}

TEST(InflationThrust, ScheduledInflationGivesTheSameDropWithRk4AndDopri5) {
  // The scheduled start lands on an RK4 step; dopri5 takes it at the end of the step that reaches it
  // (until the events locate it) and refreshes its reused stage. The runs agree to the size of that delay.
  Parachute p = makeParachute(0);
  p.projected_diameter = 6.0;
  p.added_mass_axial = 1.0;
  p.added_mass_normal = 0.5;
  p.fill_time = 0.6;
  p.fill_exponent = 2.0;
  p.inflation_start = 1.0;
  const Model m = makePointCanopy(100.0, 1.2, p, Vector3d(0.0, -kG, 0.0));
  double vy[2];
  for (int k = 0; k < 2; ++k) {
    SimulationSettings set;
    set.end_time = 4.0;
    set.step = 1e-4;
    if (k == 1) {
      set.integrator = "dopri5";
      set.max_step = 1e-3;
    }
    Simulator sim(m, set, makeState(m, Vector3d(0.0, 2000.0, 0.0), Vector3d::Zero()));
    sim.run(nullptr);
    vy[k] = sim.state().qd[1];
    EXPECT_DOUBLE_EQ(findCanopyState(m, sim.state(), 0).inflation_start, 1.0);
  }
  RecordProperty("rk4_vs_dopri5", fmt(std::abs(vy[1] / vy[0] - 1.0)));
  EXPECT_NEAR(vy[1], vy[0], 1e-4 * std::abs(vy[0]));
  EXPECT_GT(vy[0], -10.0);  // slowed from about 12 m/s at 1 s toward v_t = 5.7 m/s
}

// ---------------------------------------------------------------------------------------------------
// Config
// ---------------------------------------------------------------------------------------------------

const char* kConfigHead = R"(
[simulation]
end_time = 1.0
step = 1e-3
[[virtual_body]]
name = "payload"
type = "cartesian"
[[virtual_body]]
name = "riser"
parent = "payload"
type = "cable"
q = [0.0, 10.0, 0.0]
[[body]]
name = "payload"
virtual_body = "payload"
mass = 100.0
position = [0.0, 1000.0, 0.0]
[[body]]
name = "canopy"
virtual_body = "riser"
mass = 5.0
com = [0.0, 0.5, 0.0]
)";

TEST(ParachuteConfig, ReadsEveryKeyInSIUnits) {
  const LoadedModel lm = loadModelString(std::string(kConfigHead) + R"(
[[parachute]]
name = "main"
body = "canopy"
axis = [0.0, 2.0, 0.0]
center_of_pressure = [0.0, 1.5, 0.0]
nominal_diameter = 12.0
projected_diameter = 8.0
reference_area = 110.0
axial_coefficient = [[0.0, 0.8], [30.0, 0.6], [180.0, -0.2]]
normal_coefficient = [[0.0, 0.0], [90.0, 0.3]]
moment_coefficient = [[0.0, 0.0], [20.0, -0.05]]
cmq = -0.4
added_mass_axial = 0.9
added_mass_normal = 0.45
inflation_start = 0.5
start_drag_area = 0.5
fill_constant = 6.0
fill_exponent = 2.0
overshoot = 0.1
overshoot_decay = 0.25
[[parachute.reef]]
drag_area = 10.0
disreef_time = 2.0
fill_time = 0.4
[[parachute.reef]]
drag_area = 30.0
disreef_time = 4.0
fill_constant = 3.0
)");
  ASSERT_EQ(lm.model.parachutes.size(), 1u);
  const Parachute& p = lm.model.parachutes[0];
  EXPECT_EQ(p.body, lm.model.findBody("canopy"));
  EXPECT_EQ(p.vbody, lm.model.findVirtualBody("riser"));
  EXPECT_TRUE(matricesNear(p.axis, Vector3d::UnitY(), 0.0));
  EXPECT_TRUE(matricesNear(p.center_of_pressure, Vector3d(0.0, 2.0, 0.0), 0.0));  // from the body's CoM
  EXPECT_EQ(p.nominal_diameter, 12.0);
  EXPECT_EQ(p.projected_diameter, 8.0);
  EXPECT_EQ(p.reference_area, 110.0);
  EXPECT_NEAR(p.drag_area, 0.8 * 110.0, 1e-12);  // C_A(0) S0 without drag_area
  EXPECT_NEAR(p.axial.alpha[1], 30.0 * kDeg, 1e-15);
  EXPECT_NEAR(p.axial.at(15.0 * kDeg), 0.7, 1e-12);
  EXPECT_NEAR(p.normal.at(45.0 * kDeg), 0.15, 1e-12);
  EXPECT_NEAR(p.moment.at(90.0 * kDeg), -0.05, 1e-12);
  EXPECT_EQ(p.cmq, -0.4);
  EXPECT_EQ(p.added_mass_axial, 0.9);
  EXPECT_EQ(p.added_mass_normal, 0.45);
  EXPECT_EQ(p.inflation_start, 0.5);
  EXPECT_EQ(p.start_drag_area, 0.5);
  EXPECT_EQ(p.fill_constant, 6.0);
  EXPECT_EQ(p.fill_time, 0.0);
  EXPECT_EQ(p.fill_exponent, 2.0);
  EXPECT_EQ(p.overshoot, 0.1);
  EXPECT_EQ(p.overshoot_decay, 0.25);
  ASSERT_EQ(p.reef.size(), 2u);
  EXPECT_EQ(p.reef[0].drag_area, 10.0);
  EXPECT_EQ(p.reef[0].disreef_time, 2.0);
  EXPECT_EQ(p.reef[0].fill_time, 0.4);
  EXPECT_EQ(p.reef[1].fill_constant, 3.0);
  EXPECT_EQ(p.initial_phase, CanopyPhase::Packed);
  EXPECT_EQ(lm.initial_state.discrete.canopies.size(), 1u);
}

TEST(ParachuteConfig, DefaultsAreTheDocumentedOnes) {
  const LoadedModel lm = loadModelString(std::string(kConfigHead) + R"(
[[parachute]]
name = "main"
body = "canopy"
nominal_diameter = 9.0
drag_coefficient = 0.8
initial_phase = "inflated"
)");
  const Parachute& p = lm.model.parachutes[0];
  EXPECT_TRUE(matricesNear(p.axis, Vector3d::UnitY(), 0.0));
  EXPECT_TRUE(matricesNear(p.center_of_pressure, Vector3d(0.0, 0.5, 0.0), 0.0));  // the CoM
  EXPECT_NEAR(p.projected_diameter, 6.0, 1e-12);
  EXPECT_NEAR(p.reference_area, M_PI / 4.0 * 81.0, 1e-12);
  EXPECT_NEAR(p.drag_area, 0.8 * M_PI / 4.0 * 81.0, 1e-12);
  EXPECT_TRUE(p.axial.empty());
  EXPECT_EQ(p.cmq, 0.0);
  EXPECT_EQ(p.added_mass_axial, 0.0);
  EXPECT_EQ(p.fill_exponent, 1.0);
  EXPECT_TRUE(std::isnan(p.inflation_start));
  EXPECT_EQ(findCanopyPhase(lm.model, lm.initial_state, 0), CanopyPhase::Inflated);
  EXPECT_NEAR(findDragArea(lm.model, lm.initial_state, 0), p.drag_area, 1e-12);
  EXPECT_NEAR(findCanopyRadius(lm.model, lm.initial_state, 0), 3.0, 1e-12);
}

TEST(ParachuteConfig, TheExampleDropReachesTerminalSpeed) {
  // configs/examples/parachute_drop.toml: the canopy opens after 1 s and the system settles at
  // v_t = sqrt(2 (m_p + m_c) g / (ρ(h) (C_D S)_total)), ρ at the payload's altitude at the end.
  const LoadedModel lm = loadModelFile(std::string(PPSIM_SOURCE_DIR) + "/configs/examples/parachute_drop.toml");
  const RunOutcome out = simulate(lm);
  ASSERT_TRUE(out.ok) << out.reason;
  const Trajectory& tr = out.trajectory;
  const std::size_t last = tr.rows() - 1;
  const auto col = [&](const std::string& n) { return static_cast<std::size_t>(tr.column(n)); };
  const Model& m = lm.model;
  double mass = 0.0, cds = 0.0;
  for (const RealBody& b : m.bodies) mass += b.mass;
  for (const BodyDrag& dr : m.drags) cds += dr.drag_area;
  for (const Parachute& p : m.parachutes) cds += p.drag_area;
  const double rho = m.atmosphere.at(m.atmosphere.findAltitude(tr.at(last, col("payload.y")))).density;
  const double vt = std::sqrt(2.0 * mass * kG / (rho * cds));
  RecordProperty("terminal_speed_relative_error", fmt(std::abs(-tr.at(last, col("payload.vy")) / vt - 1.0)));
  EXPECT_NEAR(-tr.at(last, col("payload.vy")), vt, 0.01 * vt);
  // It fell freely for 1 s first.
  for (std::size_t r = 0; r < tr.rows() && tr.at(r, 0) <= 1.0 + 1e-9; ++r)
    EXPECT_NEAR(tr.at(r, col("payload.vy")), -kG * tr.at(r, 0), 1e-6) << tr.at(r, 0);
}

}  // namespace
