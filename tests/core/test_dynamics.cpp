// Kane's equation two ways (Eqs. 9-12 explicitly, and the articulated-body recursion), and λ checked
// column by column against inverse dynamics driven by unit accelerations.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "core/data.hpp"
#include "core/dynamics.hpp"
#include "core/errors.hpp"
#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "tests/support/compare.hpp"
#include "tests/support/models.hpp"

using namespace ppsim;
using ppsim::test::matricesNear;

namespace {

struct Case {
  int n;
  bool added_mass, locks;
};

void prepare(const Model& m, Data& d, const State& s) {
  computeKinematics_BaseToTip(m, d, s);
  computePartials_BaseToTip(m, d);
  computeForces(m, d, s);
  computeBodyInertias(m, d);
}

Model withLoads(Model m) {
  // an applied force and torque on every other body, so μ has external terms of every kind
  for (int i = 0; i < m.numVirtualBodies(); i += 2) {
    AppliedLoad l;
    l.name = "load" + std::to_string(i);
    l.vbody = i;
    l.point = Vector3d(0.3, -0.2, 0.1);
    l.force = Vector3d(5.0, -3.0, 2.0 * i);
    l.torque = Vector3d(-1.0, 0.5, 0.25);
    l.body_frame = (i % 4 == 0);
    m.loads.push_back(l);
  }
  m.finalize();
  return m;
}

}  // namespace

class DynamicsTwoWays : public ::testing::TestWithParam<Case> {};

TEST_P(DynamicsTwoWays, ArticulatedEqualsExplicitKane) {
  const Case c = GetParam();
  const Model m = withLoads(test::makeRandomTree(c.n, 11u + static_cast<unsigned>(c.n), c.added_mass, c.locks));
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const State s = test::makeRandomState(m, seed);
    Data d(m);
    evaluate(m, d, s, Solver::Reference);
    const Eigen::VectorXd ref = d.dyn.qdd;
    evaluate(m, d, s, Solver::Articulated);
    EXPECT_TRUE(matricesNear(d.dyn.qdd, ref, test::kRoundoff)) << "n = " << c.n << ", seed " << seed;
    EXPECT_GT(ref.norm(), 1e-3);  // a real test: accelerations are not trivially zero
  }
}

TEST_P(DynamicsTwoWays, LambdaIsSymmetricPositiveDefiniteAndMatchesUnitAccelerations) {
  const Case c = GetParam();
  const Model m = withLoads(test::makeRandomTree(c.n, 7u + static_cast<unsigned>(c.n), c.added_mass, c.locks));
  const State s = test::makeRandomState(m, 3);
  Data d(m);
  prepare(m, d, s);
  computeMassMatrixAndBias_Reference(m, d);
  const Eigen::MatrixXd lambda = d.dyn.lambda;
  const Eigen::VectorXd mu = d.dyn.mu;
  EXPECT_TRUE(matricesNear(lambda, lambda.transpose(), 1e-12));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(lambda);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);

  // λ e_k = ID(e_k) − ID(0); −ID(0) = μ. Locked components have unit rows in λ and none in ID.
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.nq());
  const Eigen::VectorXd id0 = computeInverseDynamics(m, d, zero);
  Eigen::VectorXd mu_free = mu;
  Eigen::MatrixXd lambda_id(m.nq(), m.nq());
  for (int k = 0; k < m.nq(); ++k) {
    Eigen::VectorXd e = zero;
    e[k] = 1.0;
    lambda_id.col(k) = computeInverseDynamics(m, d, e) - id0;
  }
  for (int i = 0; i < m.numVirtualBodies(); ++i)
    for (int cc = 0; cc < 3; ++cc)
      if (m.vbodies[i].locked[cc]) {
        const int k = 3 * i + cc;
        lambda_id.row(k).setZero();
        lambda_id.col(k).setZero();
        lambda_id(k, k) = 1.0;
        mu_free[k] = -id0[k];
      }
  EXPECT_TRUE(matricesNear(lambda_id, lambda, test::kRoundoff));
  EXPECT_TRUE(matricesNear(-id0, mu_free, test::kRoundoff));
}

INSTANTIATE_TEST_SUITE_P(Trees, DynamicsTwoWays,
                         ::testing::Values(Case{1, false, false}, Case{2, false, false}, Case{6, false, false},
                                           Case{6, true, false}, Case{9, true, true}, Case{20, true, true}));

TEST(Dynamics, Fig14bTreeAgreesBothWays) {
  const Model m = test::makeFig14bTree();
  const State s = test::makeRandomState(m, 5);
  Data d(m);
  evaluate(m, d, s, Solver::Reference);
  const Eigen::VectorXd ref = d.dyn.qdd;
  evaluate(m, d, s, Solver::Articulated);
  EXPECT_TRUE(matricesNear(d.dyn.qdd, ref, test::kRoundoff));
}

// A model that is one cartesian root takes the special cases at the top of computeKinematics_BaseToTip and
// computeAccelerations_Articulated. The same root with a child (an euler VGC, every component locked, no body on it)
// takes the general loop and recursion and must give the same kinematics (R, ω, r_a, S_J, c_J exactly: the special
// case only drops products by I and 0; r_h = R q, p and v to round-off, since the compiler may contract R q into
// multiply-adds differently in the two places) and the same q̈ (to round-off), and the explicit Kane solve the same
// q̈: three rigid bodies off the origin with inertia, apparent mass in a wind with a rate, a mount, an applied load,
// every pattern of locks, random states.
TEST(Dynamics, CartesianRootSpecialCaseIsTheGeneralPass) {
  double worst = 0.0;
  for (int locks = 0; locks < 7; ++locks) {  // all three locked is below
    Model one = test::makeRandomTree(3, 21u + static_cast<unsigned>(locks), true);
    for (RealBody& b : one.bodies) b.vbody = 0;  // all three bodies on the root
    one.vbodies.resize(1);
    one.vbodies[0].mount = Matrix3d(Eigen::AngleAxisd(0.7, Vector3d(1.0, -2.0, 0.5).normalized()));
    one.vbodies[0].attach = locks % 2 ? Vector3d(0.5, -1.0, 2.0) : Vector3d::Zero();
    for (int c = 0; c < 3; ++c) one.vbodies[0].locked[static_cast<std::size_t>(c)] = (locks >> c) & 1;
    one = withLoads(one);
    // A wind with a rate along the path (a gust, a profile): the apparent mass's velocity force M_a ẇ, which with
    // ω = 0 is the whole of the bias force the special case sums itself (without wind it is zero).
    one.wind.constant = Vector3d(2.0, 0.0, 1.0);
    one.wind.profile = WindProfile({{-5.0, 0.0, 0.0}, {5.0, 30.0, -20.0}});
    one.wind.gusts.emplace_back(0.0, 1.0, Vector3d(5.0, -2.0, 3.0));
    Model two = one;
    two.vbodies.push_back({"still", 0, Vector3d(0.2, 0.1, -0.3), VgcType::Euler, {true, true, true}, Matrix3d::Identity()});
    two.finalize();
    for (unsigned seed = 1; seed <= 4; ++seed) {
      SCOPED_TRACE("locks " + std::to_string(locks) + ", seed " + std::to_string(seed));
      const State s1 = test::makeRandomState(one, seed);
      State s2(two);
      s2.t = s1.t;
      s2.q.head<3>() = s1.q;
      s2.qd.head<3>() = s1.qd;
      s2.q.tail<3>() = Vector3d(0.1, -0.2, 0.3);
      Data d1(one), d2(two);
      evaluate(one, d1, s1, Solver::Articulated);
      evaluate(two, d2, s2, Solver::Articulated);
      double fluid = 0.0;  // the apparent mass's velocity force is really there
      for (const Vector6d& aw : d1.body.added_wrench) fluid = std::max(fluid, aw.tail<3>().norm());
      EXPECT_GT(fluid, 1.0);
      const auto &k1 = d1.kin, &k2 = d2.kin;
      EXPECT_TRUE(k1.R[0] == k2.R[0] && k1.w[0] == k2.w[0] && k1.r_a[0] == k2.r_a[0] && k1.S_J[0] == k2.S_J[0] &&
                  k1.c_J[0] == k2.c_J[0]);
      EXPECT_TRUE(matricesNear(k1.r_h[0], k2.r_h[0], test::kRoundoff) && matricesNear(k1.p[0], k2.p[0], test::kRoundoff) &&
                  matricesNear(k1.v[0], k2.v[0], test::kRoundoff));
      EXPECT_EQ(k1.cos_singular[0], k2.cos_singular[0]);
      const Eigen::VectorXd qdd = d1.dyn.qdd;
      EXPECT_TRUE(matricesNear(qdd, d2.dyn.qdd.head<3>(), test::kRoundoff));
      EXPECT_TRUE(d2.dyn.qdd.tail<3>().isZero(0.0));
      worst = std::max(worst, (qdd - d2.dyn.qdd.head<3>()).cwiseAbs().maxCoeff() / qdd.cwiseAbs().maxCoeff());
      evaluate(one, d1, s1, Solver::Reference);
      EXPECT_TRUE(matricesNear(qdd, d1.dyn.qdd, test::kRoundoff));
      for (int c = 0; c < 3; ++c)
        if (one.vbodies[0].locked[static_cast<std::size_t>(c)]) {
          EXPECT_EQ(qdd[c], 0.0);
        }
      EXPECT_GT(qdd.norm(), 1e-3);  // gravity and the loads accelerate the free components
    }
  }
  std::printf("[ measured ] cartesian root special case against the general pass: worst relative difference %.2e\n", worst);
  // Every component locked: nothing moves, and it is no singular joint.
  Model still = test::makeRandomTree(1, 5u);
  still.vbodies[0].locked = {true, true, true};
  still.finalize();
  Data d(still);
  const State s = test::makeRandomState(still, 1);
  evaluate(still, d, s, Solver::Articulated);
  EXPECT_TRUE(d.dyn.qdd.isZero(0.0));
  // A root with no mass cannot resist its motion: the same error as the general pass's.
  Model massless = test::makeRandomTree(1, 5u);
  massless.bodies[0].mass = 0.0;
  massless.finalize();
  Data dm(massless);
  try {
    evaluate(massless, dm, test::makeRandomState(massless, 1), Solver::Articulated);
    FAIL() << "expected a SimulationError";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("'vb0'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("singular"), std::string::npos) << e.what();
  }
}

TEST(Dynamics, CableLineGeneralizedForceIsMinusTensionOnD) {
  // Eq. (18): a line along a cable VGC acts on d alone, with −f. The same line written as a two-point
  // line between the parent attachment and the child origin (Eqs. 5-6) must give the same μ.
  Model a = test::makeCableChain(4);
  Model b = a;
  for (auto& l : b.lines) l.cable_vbody = -1;  // keep a/b endpoints filled in by finalize()
  b.finalize();
  const State s = test::makeRandomState(a, 9);
  Data da(a), db(b);
  prepare(a, da, s);
  prepare(b, db, s);
  computeMassMatrixAndBias_Reference(a, da);
  computeMassMatrixAndBias_Reference(b, db);
  EXPECT_TRUE(matricesNear(da.dyn.mu, db.dyn.mu, test::kRoundoff));
  for (std::size_t l = 0; l < a.lines.size(); ++l) EXPECT_NEAR(da.forces.line_tension[l], db.forces.line_tension[l], 1e-9);
  double total = 0.0;
  for (double f : da.forces.line_tension) total += f;
  EXPECT_GT(total, 0.0);  // some line is taut in this state
}

TEST(Dynamics, SingularJointNamesBodyAndCoordinate) {
  // A point mass on an euler VGC: nothing resists its rotation.
  Model m;
  m.vbodies.push_back({"pos", -1, Vector3d::Zero(), VgcType::Cartesian, {}, Matrix3d::Identity()});
  m.vbodies.push_back({"rot", 0, Vector3d::Zero(), VgcType::Euler, {}, Matrix3d::Identity()});
  RealBody b;
  b.name = "pt";
  b.vbody = 1;
  b.mass = 1.0;
  m.bodies.push_back(b);
  m.finalize();
  State s(m);
  Data d(m);
  try {
    evaluate(m, d, s, Solver::Articulated);
    FAIL() << "expected a SimulationError";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("'rot'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("singular"), std::string::npos) << e.what();
  }
  EXPECT_THROW(evaluate(m, d, s, Solver::Reference), std::exception);
}

TEST(Dynamics, EulerGimbalLockIsAnErrorNotANaN) {
  Model m = test::makeRandomTree(3, 4);
  State s = test::makeRandomState(m, 2);
  int eul = -1;
  for (int i = 0; i < m.numVirtualBodies(); ++i)
    if (m.vbodies[i].type == VgcType::Euler) eul = i;
  ASSERT_GE(eul, 0);
  s.q[3 * eul + 2] = M_PI / 2 - 1e-5;
  Data d(m);
  try {
    evaluate(m, d, s);
    FAIL() << "expected a SimulationError";
  } catch (const std::exception& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("'" + m.vbodies[eul].name + "'.theta"), std::string::npos) << w;
    EXPECT_NE(w.find("t = 0.3"), std::string::npos) << w;
  }
}
