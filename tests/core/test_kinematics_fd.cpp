// Finite-difference checks of the tree kinematics (KANE.md, Eqs. 1-4): the partial velocities α_i, β_i
// against differentiated positions and rotations, v = αq̇ and ω = βq̇ against the core's velocities and
// against d/dt along a path in q, σ and η against d/dt of the velocities along a path with q̈ ≠ 0, and
// the fast path's motion subspace S and bias c against the same derivatives.
#include <cmath>
#include <cstdio>
#include <ostream>
#include <functional>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/data.hpp"
#include "core/kinematics.hpp"
#include "tests/support/compare.hpp"
#include "tests/support/models.hpp"

using namespace ppsim;
using ppsim::test::matricesNear;

namespace {

// Fourth-order central difference f'(0) ≈ (f(−2h) − 8f(−h) + 8f(h) − f(2h)) / (12h). Its truncation
// error is h⁴/30·|f⁽⁵⁾| and its round-off about 1.5·ε·|f|/h (ε = 2.2e-16).
//
// In q (angles in rad, lengths in m): h = 1e-3. f⁽⁵⁾ of a position is bounded by the tree's extent
// (≲ 10 m for these trees), so truncation ≲ 3e-13 m and round-off ≲ 1.5·2.2e-16·10/1e-3 ≈ 3e-12 m.
constexpr double kStepQ = 1e-3;
// In time: q̇ ~ 2/s per coordinate stacks up to |ω| ≲ 10 rad/s along a branch; f⁽⁵⁾ ≲ L·|ω|⁵ ≈ 1e6 m/s⁵, so
// h = 1e-4 s gives truncation ≲ 3e-12 and round-off ≲ 1.5·2.2e-16·50/1e-4 ≈ 2e-10 on velocities ~50 m/s.
constexpr double kStepT = 1e-4;
// Both budgets are ≤ ~2e-10 (relative to max(1, |value|) in matricesNear); 1e-9 is the agreement KANE.md
// quotes, kept as the bar with a margin of ≥ 5 over the estimates.
constexpr double kFdTol = 1e-9;

Eigen::VectorXd centralDifference(const std::function<Eigen::VectorXd(double)>& f, double h) {
  return (f(-2.0 * h) - 8.0 * f(-h) + 8.0 * f(h) - f(2.0 * h)) / (12.0 * h);
}

// Rotation vector φ with exp(S(φ)) = R.
Vector3d rotationVector(const Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Data kinematicsAt(const Model& m, const State& s) {
  Data d(m);
  computeKinematics_BaseToTip(m, d, s);
  computePartials_BaseToTip(m, d);
  return d;
}

// A second point fixed in every virtual body besides the CoM of its real body (body frame) [m].
const Vector3d kExtraPoint(0.3, -0.7, 0.4);

// Points checked on virtual body i: the CoM of each real body on it and kExtraPoint.
std::vector<Vector3d> pointsOn(const Model& m, int i) {
  std::vector<Vector3d> pts{kExtraPoint};
  for (int b : m.bodies_on[i]) pts.push_back(m.bodies[b].com);
  return pts;
}

bool isFree(const Model& m, int k) { return !m.vbodies[k / 3].locked[k % 3]; }

// A random q̈ for the free components (zero for locked ones, which never move).
Eigen::VectorXd randomQdd(const Model& m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::VectorXd qdd(m.nq());
  for (int k = 0; k < m.nq(); ++k) qdd[k] = isFree(m, k) ? u(rng) : 0.0;
  return qdd;
}

struct Case {
  int n;
  unsigned tree_seed;
  bool locks;
};

std::string describe(const Case& c) {
  return "n = " + std::to_string(c.n) + ", tree seed " + std::to_string(c.tree_seed) + (c.locks ? ", locks" : "");
}

void PrintTo(const Case& c, std::ostream* os) { *os << describe(c); }

constexpr unsigned kStateSeeds[] = {1u, 2u, 3u};

}  // namespace

class KinematicsFd : public ::testing::TestWithParam<Case> {
 protected:
  Model model_ = test::makeRandomTree(GetParam().n, GetParam().tree_seed, false, GetParam().locks);
};

// α_i, β_i (Eqs. 1, 3) and α_P = α_i − S(R_i c) β_i of points P against ∂p/∂q_k and the rotation vector of
// R(q + s e_k) R(q)ᵀ differentiated in s. Columns of non-ancestors must vanish (the FD shows it too);
// columns of locked components must be exactly zero.
TEST_P(KinematicsFd, PartialVelocitiesMatchDifferentiatedPositionsAndRotations) {
  const Model& m = model_;
  const int n = m.numVirtualBodies();
  int locked_seen = 0;
  double worst = 0.0;
  for (unsigned seed : kStateSeeds) {
    const State s0 = test::makeRandomState(m, seed);
    const Data d0 = kinematicsAt(m, s0);
    for (int i = 0; i < n; ++i) {
      const auto pts = pointsOn(m, i);
      // Rows: p_i, φ_i, then p_P for each point; columns: the free components of q.
      const int rows = 3 * (2 + static_cast<int>(pts.size()));
      Eigen::MatrixXd fd = Eigen::MatrixXd::Zero(rows, m.nq()), an = fd;
      for (int k = 0; k < m.nq(); ++k) {
        if (!isFree(m, k)) {
          ++locked_seen;
          EXPECT_EQ(d0.partials.alpha[i].col(k).norm(), 0.0) << describe(GetParam()) << ", body " << i << ", dof " << k;
          EXPECT_EQ(d0.partials.beta[i].col(k).norm(), 0.0) << describe(GetParam()) << ", body " << i << ", dof " << k;
          continue;
        }
        auto f = [&](double e) {
          State s = s0;
          s.q[k] += e;
          Data d(m);
          computeKinematics_BaseToTip(m, d, s);
          Eigen::VectorXd out(rows);
          out.segment<3>(0) = d.kin.p[i];
          out.segment<3>(3) = rotationVector(d.kin.R[i] * d0.kin.R[i].transpose());
          for (std::size_t j = 0; j < pts.size(); ++j)
            out.segment<3>(6 + 3 * static_cast<int>(j)) = d.kin.p[i] + d.kin.R[i] * pts[j];
          return out;
        };
        fd.col(k) = centralDifference(f, kStepQ);
        const Vector3d a = d0.partials.alpha[i].col(k), b = d0.partials.beta[i].col(k);
        an.col(k).segment<3>(0) = a;
        an.col(k).segment<3>(3) = b;
        for (std::size_t j = 0; j < pts.size(); ++j)
          an.col(k).segment<3>(6 + 3 * static_cast<int>(j)) = a - skew(d0.kin.R[i] * pts[j]) * b;  // α_P
      }
      EXPECT_TRUE(matricesNear(an, fd, kFdTol)) << describe(GetParam()) << ", state seed " << seed << ", body " << i;
      worst = std::max(worst, (an - fd).cwiseAbs().maxCoeff() / std::max(1.0, fd.cwiseAbs().maxCoeff()));
      EXPECT_GT(fd.norm(), 0.1);  // the body really moves with q
    }
  }
  if (GetParam().locks) {
    EXPECT_GT(locked_seen, 0);
  }
  RecordProperty("max_rel_error", std::to_string(worst));
  std::printf("[ fd ] %s: max |α,β − FD| / scale = %.3g (tol %.1g)\n", describe(GetParam()).c_str(), worst, kFdTol);
}

// v_i = α_i q̇, ω_i = β_i q̇ (Eqs. 1, 3) equal the recursive velocities, the S_i q̇_i of the fast path is the
// velocity of i relative to its parent's motion, and the S_i blocks equal the own-column blocks of α, β.
TEST_P(KinematicsFd, VelocitiesArePartialsTimesRatesAndMotionSubspaceIsConsistent) {
  const Model& m = model_;
  for (unsigned seed : kStateSeeds) {
    const State s0 = test::makeRandomState(m, seed);
    const Data d = kinematicsAt(m, s0);
    for (int i = 0; i < m.numVirtualBodies(); ++i) {
      const std::string where = describe(GetParam()) + ", state seed " + std::to_string(seed) + ", body " + std::to_string(i);
      const Vector3d v = d.partials.alpha[i] * s0.qd, w = d.partials.beta[i] * s0.qd;
      EXPECT_TRUE(matricesNear(v, d.kin.v[i], test::kRoundoff)) << where;
      EXPECT_TRUE(matricesNear(w, d.kin.w[i], test::kRoundoff)) << where;
      for (const Vector3d& c : pointsOn(m, i)) {
        const PointKinematics pk = findPointKinematics(d, i, c);
        const Vector3d vP = (d.partials.alpha[i] - skew(pk.r) * d.partials.beta[i]) * s0.qd;  // α_P q̇
        EXPECT_TRUE(matricesNear(pk.v, vP, test::kRoundoff)) << where;
        EXPECT_TRUE(matricesNear(pk.p, Vector3d(d.kin.p[i] + d.kin.R[i] * c), test::kRoundoff)) << where;
      }
      // S_i = [β_i; α_i] restricted to i's own columns.
      Matrix63d S_partials;
      S_partials.topRows<3>() = d.partials.beta[i].middleCols<3>(3 * i);
      S_partials.bottomRows<3>() = d.partials.alpha[i].middleCols<3>(3 * i);
      EXPECT_TRUE(matricesNear(d.kin.S[i], S_partials, test::kRoundoff)) << where;
      // S_i q̇_i = (ω_i − ω_p, v_i − v_p − ω_p × r), r = r_a + r_h the offset of i's origin from the parent's.
      const int par = m.vbodies[i].parent;
      const Vector3d wp = par >= 0 ? d.kin.w[par] : Vector3d::Zero();
      const Vector3d vp = par >= 0 ? d.kin.v[par] : Vector3d::Zero();
      const Vector3d pp = par >= 0 ? d.kin.p[par] : Vector3d::Zero();
      Vector6d rel;
      rel.head<3>() = d.kin.w[i] - wp;
      rel.tail<3>() = d.kin.v[i] - vp - wp.cross(d.kin.p[i] - pp);
      EXPECT_TRUE(matricesNear(Vector6d(d.kin.S[i] * s0.qd.segment<3>(3 * i)), rel, test::kRoundoff)) << where;
      EXPECT_TRUE(matricesNear(Vector3d(d.kin.r_a[i] + d.kin.r_h[i]), Vector3d(d.kin.p[i] - pp), test::kRoundoff)) << where;
      // locked components have zero columns in S
      for (int c = 0; c < 3; ++c)
        if (m.vbodies[i].locked[c]) {
          EXPECT_EQ(d.kin.S[i].col(c).norm(), 0.0) << where;
        }
    }
  }
}

// Along q(t) = q + t q̇ + t²/2 q̈ (so q̇(t) = q̇ + t q̈): dp_i/dt = v_i, d/dt of the rotation vector of
// R_i(t) R_i(0)ᵀ = ω_i (i.e. Ṙ Rᵀ = S(ω)), dv_i/dt = α_i q̈ + η_i (Eq. 4), dω_i/dt = β_i q̈ + σ_i (Eq. 2),
// and the same for points: v̇_P = α_P q̈ + η_P with η_P = η_i − S(r) σ_i + ω_i × (ω_i × r).
TEST_P(KinematicsFd, VelocitiesAndAccelerationsMatchTimeDerivativesAlongAPath) {
  const Model& m = model_;
  const int n = m.numVirtualBodies();
  double worst = 0.0;
  for (unsigned seed : kStateSeeds) {
    const State s0 = test::makeRandomState(m, seed);
    const Eigen::VectorXd qdd = randomQdd(m, 100u + seed);
    const Data d0 = kinematicsAt(m, s0);
    // Per body: p, φ, v, ω, then (p_P, v_P) per point.
    std::vector<int> offset(n + 1, 0);
    for (int i = 0; i < n; ++i) offset[i + 1] = offset[i] + 12 + 6 * static_cast<int>(pointsOn(m, i).size());
    auto f = [&](double t) {
      State s = s0;
      s.q = s0.q + t * s0.qd + 0.5 * t * t * qdd;
      s.qd = s0.qd + t * qdd;
      Data d(m);
      computeKinematics_BaseToTip(m, d, s);
      Eigen::VectorXd out(offset[n]);
      for (int i = 0; i < n; ++i) {
        int o = offset[i];
        out.segment<3>(o) = d.kin.p[i];
        out.segment<3>(o + 3) = rotationVector(d.kin.R[i] * d0.kin.R[i].transpose());
        out.segment<3>(o + 6) = d.kin.v[i];
        out.segment<3>(o + 9) = d.kin.w[i];
        o += 12;
        for (const Vector3d& c : pointsOn(m, i)) {
          const PointKinematics pk = findPointKinematics(d, i, c);
          out.segment<3>(o) = pk.p;
          out.segment<3>(o + 3) = pk.v;
          o += 6;
        }
      }
      return out;
    };
    const Eigen::VectorXd fd = centralDifference(f, kStepT);
    Eigen::VectorXd an(offset[n]);
    for (int i = 0; i < n; ++i) {
      const auto& k = d0.kin;
      const auto& al = d0.partials.alpha[i];
      const auto& be = d0.partials.beta[i];
      int o = offset[i];
      an.segment<3>(o) = k.v[i];
      an.segment<3>(o + 3) = k.w[i];
      an.segment<3>(o + 6) = al * qdd + k.eta[i];    // Eq. (4)
      an.segment<3>(o + 9) = be * qdd + k.sigma[i];  // Eq. (2)
      o += 12;
      for (const Vector3d& c : pointsOn(m, i)) {
        const Vector3d r = k.R[i] * c;
        an.segment<3>(o) = k.v[i] + k.w[i].cross(r);
        an.segment<3>(o + 3) = (al - skew(r) * be) * qdd + k.eta[i] - r.cross(k.sigma[i]) + k.w[i].cross(k.w[i].cross(r));
        o += 6;
      }
    }
    EXPECT_TRUE(matricesNear(an, fd, kFdTol)) << describe(GetParam()) << ", state seed " << seed;
    worst = std::max(worst, (an - fd).cwiseAbs().maxCoeff() / std::max(1.0, fd.cwiseAbs().maxCoeff()));
    // A real test: the accelerations are not trivially zero, and q̈ matters.
    EXPECT_GT(qdd.norm(), 1.0);
    EXPECT_GT(fd.norm(), 1.0);
  }
  std::printf("[ fd ] %s: max |(v, ω, v̇, ω̇) − d/dt| / scale = %.3g (tol %.1g)\n", describe(GetParam()).c_str(), worst, kFdTol);
}

// The fast path's bias c_i: with A_i = (ω̇_i, v̇_i) from finite differences along the same path,
// A_i = (ω̇_p, v̇_p + ω̇_p × r) + c_i + S_i q̈_i (the spatial-acceleration recursion the articulated solver uses).
TEST_P(KinematicsFd, BiasAccelerationMatchesDifferentiatedRelativeMotion) {
  const Model& m = model_;
  const int n = m.numVirtualBodies();
  for (unsigned seed : kStateSeeds) {
    const State s0 = test::makeRandomState(m, seed);
    const Eigen::VectorXd qdd = randomQdd(m, 200u + seed);
    const Data d0 = kinematicsAt(m, s0);
    auto f = [&](double t) {
      State s = s0;
      s.q = s0.q + t * s0.qd + 0.5 * t * t * qdd;
      s.qd = s0.qd + t * qdd;
      Data d(m);
      computeKinematics_BaseToTip(m, d, s);
      Eigen::VectorXd out(6 * n);
      for (int i = 0; i < n; ++i) {
        out.segment<3>(6 * i) = d.kin.w[i];
        out.segment<3>(6 * i + 3) = d.kin.v[i];
      }
      return out;
    };
    const Eigen::VectorXd A = centralDifference(f, kStepT);  // (ω̇_i, v̇_i) per body
    double cnorm = 0.0;
    for (int i = 0; i < n; ++i) {
      const int par = m.vbodies[i].parent;
      const Vector3d r = d0.kin.r_a[i] + d0.kin.r_h[i];
      Vector6d Ap = Vector6d::Zero();
      if (par >= 0) {
        Ap.head<3>() = A.segment<3>(6 * par);
        Ap.tail<3>() = A.segment<3>(6 * par + 3) + A.segment<3>(6 * par).cross(r);
      }
      const Vector6d c_fd = A.segment<6>(6 * i) - Ap - d0.kin.S[i] * qdd.segment<3>(3 * i);
      // The difference of two FD accelerations: twice the budget of one.
      EXPECT_TRUE(matricesNear(d0.kin.c[i], c_fd, 2.0 * kFdTol))
          << describe(GetParam()) << ", state seed " << seed << ", body " << i;
      cnorm += d0.kin.c[i].norm();
    }
    EXPECT_GT(cnorm, 1.0);  // velocity products are present
  }
}

INSTANTIATE_TEST_SUITE_P(RandomTrees, KinematicsFd,
                         ::testing::Values(Case{6, 1u, false}, Case{6, 2u, true}, Case{12, 3u, false}, Case{12, 4u, true}),
                         [](const ::testing::TestParamInfo<Case>& p) {
                           return "n" + std::to_string(p.param.n) + "_seed" + std::to_string(p.param.tree_seed) +
                                  (p.param.locks ? "_locks" : "");
                         });

// The trees above must really contain all three VGC types (else a type would go untested).
TEST(KinematicsFdCoverage, RandomTreesUseEveryVgcType) {
  for (const Case& c : {Case{6, 1u, false}, Case{12, 3u, false}}) {
    const Model m = test::makeRandomTree(c.n, c.tree_seed);
    int count[3] = {0, 0, 0};
    for (const auto& vb : m.vbodies) ++count[static_cast<int>(vb.type)];
    for (int t = 0; t < 3; ++t) EXPECT_GT(count[t], 0) << describe(c) << ": no " << vgcTypeName(static_cast<VgcType>(t));
  }
}
