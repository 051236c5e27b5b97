// Drag on the wind-relative velocity, against closed forms in uniform air; the environment sections
// of the config.
#include <cmath>

#include <gtest/gtest.h>

#include "core/config/config.hpp"
#include "core/errors.hpp"
#include "core/simulator.hpp"

using namespace ppsim;

namespace {

// A point mass with drag area CdS in a constant atmosphere of density rho, dropped from rest.
std::string dropConfig(double rho, double cds, const std::string& wind) {
  return "[simulation]\nend_time = 20.0\nstep = 1e-3\noutput_interval = 0.5\n"
         "[environment]\natmosphere = \"constant\"\ndensity = " +
         std::to_string(rho) + "\n" + wind +
         "[[virtual_body]]\nname = \"p\"\ntype = \"cartesian\"\n"
         "[[body]]\nname = \"ball\"\nvirtual_body = \"p\"\nmass = 80.0\nposition = [0.0, 3000.0, 0.0]\n"
         "drag_area = " +
         std::to_string(cds) + "\n";
}

}  // namespace

TEST(Drag, FallFromRestFollowsTheTanhLawToTerminalVelocity) {
  // m v̇ = m g − ½ ρ C_D S v²: v(t) = v_t tanh(g t / v_t), v_t = sqrt(2 m g / (ρ C_D S)).
  const double rho = 1.0, cds = 0.5, m = 80.0, g = 9.80665;
  const LoadedModel lm = loadModelString(dropConfig(rho, cds, ""));
  Trajectory traj;
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  sim.run(&traj);
  const double vt = std::sqrt(2.0 * m * g / (rho * cds));
  const int cvy = traj.column("ball.vy"), cy = traj.column("ball.y");
  double worst = 0.0;
  for (std::size_t r = 0; r < traj.rows(); ++r) {
    const double t = traj.at(r, 0);
    const double v = vt * std::tanh(g * t / vt);
    const double y = 3000.0 - vt * vt / g * std::log(std::cosh(g * t / vt));  // ∫ v dt
    worst = std::max(worst, std::abs(-traj.at(r, static_cast<std::size_t>(cvy)) - v));
    EXPECT_NEAR(traj.at(r, static_cast<std::size_t>(cy)), y, 1e-6) << "t = " << t;
  }
  EXPECT_LT(worst, 1e-8);  // RK4 at h = 1e-3 on a smooth 1-D ODE: far below this
  EXPECT_GT(-traj.at(traj.rows() - 1, static_cast<std::size_t>(cvy)) / vt, 0.998);  // tanh(3.5): near terminal
}

TEST(Drag, ConstantWindCarriesTheBodyAtTheWindSpeed) {
  // Horizontally the body obeys m u̇ = −½ρ C_D S |v_r| (u − w): it relaxes to the wind speed w with the
  // time constant m / (½ ρ C_D S |v_r|) ≈ 1.8 s near terminal speed (17.7 m/s), so within 1e-3 by 20 s.
  const LoadedModel lm = loadModelString(dropConfig(1.0, 5.0, "[environment.wind]\nconstant = [6.0, 0.0, -2.0]\n"));
  Trajectory traj;
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  sim.run(&traj);
  const std::size_t last = traj.rows() - 1;
  EXPECT_NEAR(traj.at(last, static_cast<std::size_t>(traj.column("ball.vx"))), 6.0, 1e-3);
  EXPECT_NEAR(traj.at(last, static_cast<std::size_t>(traj.column("ball.vz"))), -2.0, 1e-3);
  // work-energy: E − W_nc = E(0), and drag did work
  const double e0 = traj.at(0, static_cast<std::size_t>(traj.column("energy.kinetic"))) +
                    traj.at(0, static_cast<std::size_t>(traj.column("energy.potential")));
  const double e1 = traj.at(last, static_cast<std::size_t>(traj.column("energy.kinetic"))) +
                    traj.at(last, static_cast<std::size_t>(traj.column("energy.potential")));
  const double w = traj.at(last, static_cast<std::size_t>(traj.column("energy.work_nc")));
  EXPECT_LT(w, -1e5);
  EXPECT_NEAR(e1 - w, e0, 1e-9 * std::abs(e0));
}

TEST(Drag, WindProfileIsInterpolatedWithHeight) {
  // Terminal horizontal speed equals the wind at the body's height; at 3000 m → 1500 m, a profile
  // that is 10 m/s above 2000 m: by 20 s (≈ 600 m fallen at 12.5 m/s) the body moves at 10 m/s.
  const LoadedModel lm = loadModelString(
      dropConfig(1.0, 50.0, "[environment.wind]\nprofile = [[0.0, 0.0, 0.0], [2000.0, 10.0, 0.0], [4000.0, 10.0, 0.0]]\n"));
  Trajectory traj;
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  sim.run(&traj);
  const std::size_t last = traj.rows() - 1;
  EXPECT_GT(traj.at(last, static_cast<std::size_t>(traj.column("ball.y"))), 2000.0);
  EXPECT_NEAR(traj.at(last, static_cast<std::size_t>(traj.column("ball.vx"))), 10.0, 1e-3);
}

TEST(Drag, LeavingTheAtmosphereIsASimulationErrorNotANaN) {
  // US76 ends at 86 km: a body thrown up past it stops the run with a message.
  const std::string cfg =
      "[simulation]\nend_time = 200.0\nstep = 1e-2\n[[virtual_body]]\nname = \"p\"\ntype = \"cartesian\"\n"
      "[[body]]\nname = \"ball\"\nvirtual_body = \"p\"\nmass = 1.0\nposition = [0.0, 85000.0, 0.0]\n"
      "velocity = [0.0, 500.0, 0.0]\ndrag_area = 1e-6\n";
  const LoadedModel lm = loadModelString(cfg);
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  try {
    sim.run(nullptr);
    FAIL() << "expected a SimulationError";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("outside the atmosphere"), std::string::npos) << e.what();
  }
}

TEST(EnvironmentConfig, InverseSquareGravityAndGroundAltitude) {
  const std::string cfg =
      "[simulation]\nend_time = 1.0\n[environment]\ngravity_model = \"inverse_square\"\nground_altitude = 1000.0\n"
      "[[virtual_body]]\nname = \"p\"\ntype = \"cartesian\"\n"
      "[[body]]\nname = \"b\"\nvirtual_body = \"p\"\nmass = 2.0\nposition = [0.0, 500.0, 0.0]\n";
  const LoadedModel lm = loadModelString(cfg);
  EXPECT_EQ(lm.model.gravity_model.kind, GravityModel::Kind::InverseSquare);
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  const Data& d = sim.evaluateNow();
  const double r = lm.model.gravity_model.radius + 1500.0;  // altitude = ground altitude + Y
  EXPECT_NEAR(d.dyn.qdd[1], -lm.model.gravity_model.mu / (r * r), 1e-12);
}

TEST(EnvironmentConfig, BadEnvironmentKeysAreLocated) {
  const std::string base = "[simulation]\nend_time = 1.0\n[environment]\n";
  const std::string body =
      "[[virtual_body]]\nname = \"p\"\ntype = \"cartesian\"\n[[body]]\nname = \"b\"\nvirtual_body = \"p\"\nmass = 1.0\n"
      "position = [0.0, 0.0, 0.0]\n";
  struct Bad {
    std::string env, needle;
  };
  for (const Bad& b :
       {Bad{"density = 1.0\n", "m:4:11: environment.density: expected density only with atmosphere = \"constant\""},
        Bad{"atmosphere = \"venus\"\n", "m:4:14: environment.atmosphere: expected one of \"us1976\" | \"mars\" | \"constant\""},
        Bad{"gravity_model = \"inverse_square\"\ngravity = [0.0, -9.0, 0.0]\n",
            "environment.gravity: expected no uniform gravity"},
        Bad{"planet_radius = 6e6\n", "environment.planet_radius: expected planet_radius only with gravity_model"},
        Bad{"ground_altitude = 90000.0\n", "environment.ground_altitude: expected an altitude inside the atmosphere model"},
        Bad{"[environment.wind]\nprofile = [[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]]\n",
            "environment.wind.profile[1]: expected a height above"},
        Bad{"[environment.wind]\nconstant = [1.0, 2.0]\n", "environment.wind.constant: expected an array of 3 numbers"},
        Bad{"[environment.wind]\ngusts = 1\n", "environment.wind.gusts: expected one of the keys"}}) {
    try {
      (void)loadModelString(base + b.env + body, "m");
      ADD_FAILURE() << "no error for: " << b.env;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(b.needle), std::string::npos) << e.what();
    }
  }
}
