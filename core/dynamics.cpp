#include "core/dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#if defined(__AVX512F__) && defined(__AVX512DQ__)  // _mm512_extractf64x2_pd is AVX-512DQ
#include <immintrin.h>
#elif defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "core/apparent_mass.hpp"
#include "core/deployment.hpp"
#include "core/errors.hpp"
#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "core/parachute.hpp"
#include "core/tensor.hpp"

namespace ppsim {

std::string describeDof(const Model& model, int k) {
  const auto& vb = model.vbodies[k / 3];
  return "'" + vb.name + "'." + vgcComponentNames(vb.type)[k % 3];
}

namespace {

[[noreturn]] void throwSingular(const Model& model, int dof, double t, const std::string& why) {
  std::ostringstream os;
  os << "virtual body " << describeDof(model, dof) << " at t = " << t << " s: " << why;
  throw SimulationError(os.str());
}

// p[0] = a, p[1] = b as one 16-byte store: GCC builds Eigen::Vector2d(a, 0.0) on the stack (two stores, then a
// packet load across them, which stalls store forwarding).
inline void storePair(double* p, double a, double b) {
#if defined(__SSE2__)
  _mm_storeu_pd(p, _mm_set_pd(b, a));
#else
  p[0] = a;
  p[1] = b;
#endif
}

// Force transform of a wrench about the child origin to the parent origin: (n + r × f, f).
inline Vector6d shiftWrench(const Vector6d& w, const Vector3d& r) {
  Vector6d out;
  out.head<3>() = w.head<3>() + r.cross(w.tail<3>());
  out.tail<3>() = w.tail<3>();
  return out;
}

// The spatial shifts of the articulated-body recursion store their sums as the pairs (0, 1), (2, 3), (4, 5): Eigen
// reads a 6-vector back in those packets, and a load across two narrower stores (3-vector halves, single elements)
// stalls store forwarding.
// out += (n + r × f, f) for w = (n, f), a wrench about the child point moved to the parent point.
template <class Out>
inline void addShiftedWrench(Out&& out, const Vector6d& w, const Vector3d& r) {
  const double fx = w[3], fy = w[4], fz = w[5];
  out.template segment<2>(0) += Eigen::Vector2d(w[0] + r.y() * fz - r.z() * fy, w[1] + r.z() * fx - r.x() * fz);
  out.template segment<2>(2) += Eigen::Vector2d(w[2] + r.x() * fy - r.y() * fx, fx);
  out.template segment<2>(4) += Eigen::Vector2d(fy, fz);
}
// out = (n + r × f, f).
inline void setShiftedWrench(Vector6d& out, const Vector6d& w, const Vector3d& r) {
  const double fx = w[3], fy = w[4], fz = w[5];
  out.segment<2>(0) = Eigen::Vector2d(w[0] + r.y() * fz - r.z() * fy, w[1] + r.z() * fx - r.x() * fz);
  out.segment<2>(2) = Eigen::Vector2d(w[2] + r.x() * fy - r.y() * fx, fx);
  out.segment<2>(4) = Eigen::Vector2d(fy, fz);
}
// out += (ω̇, a + ω̇ × r) for m = (ω̇, a): a motion at the parent point seen at the child point.
inline void addShiftedMotion(Vector6d& out, const Vector6d& m, const Vector3d& r) {
  const double wx = m[0], wy = m[1], wz = m[2];
  out.segment<2>(0) += Eigen::Vector2d(wx, wy);
  out.segment<2>(2) += Eigen::Vector2d(wz, m[3] + wy * r.z() - wz * r.y());
  out.segment<2>(4) += Eigen::Vector2d(m[4] + wz * r.x() - wx * r.z(), m[5] + wx * r.y() - wy * r.x());
}

// out += (r × f, f): addShiftedWrench of the wrench (0, f).
template <class Out>
inline void addShiftedForce(Out&& out, const Vector3d& f, const Vector3d& r) {
  const double fx = f.x(), fy = f.y(), fz = f.z();
  out.template segment<2>(0) += Eigen::Vector2d(r.y() * fz - r.z() * fy, r.z() * fx - r.x() * fz);
  out.template segment<2>(2) += Eigen::Vector2d(r.x() * fy - r.y() * fx, fx);
  out.template segment<2>(4) += Eigen::Vector2d(fy, fz);
}

// Which columns of a 6 × 6 inertia are wanted: bit 0 the left (angular) three, bit 1 the right (linear) three.
constexpr int kLeftColumns = 1, kRightColumns = 2, kAllColumns = 3;

// parent += Xᵀ I X for X = [[1, 0], [−S(r), 1]]: an inertia about the child point seen about the parent
// point, r from the parent point to the child point. Column by column (6-vectors): I X differs from I in
// its left columns, by −I_right S(r); Xᵀ then adds S(r) (bottom half) to the top half of every column. Only the
// columns in `cols` (kLeftColumns, kRightColumns) of parent are updated.
__attribute__((always_inline)) inline void addShiftedInertia(Matrix6d& parent, const Matrix6d& I, const Vector3d& r,
                                                             int cols = kAllColumns) {
  if (cols & kLeftColumns) {
    Vector6d col[3];
    col[0] = I.col(0) + r.y() * I.col(5) - r.z() * I.col(4);
    col[1] = I.col(1) + r.z() * I.col(3) - r.x() * I.col(5);
    col[2] = I.col(2) + r.x() * I.col(4) - r.y() * I.col(3);
    for (int j = 0; j < 3; ++j) addShiftedWrench(parent.col(j), col[j], r);
  }
  if (cols & kRightColumns)
    for (int j = 3; j < 6; ++j) addShiftedWrench(parent.col(j), I.col(j), r);
}

// The columns of I^A_i the recursion reads: all of them for a joint with a parent (I^a), only those of U = I^A S_J
// for a root, the halves where its S_J has columns (a cartesian root: the right ones).
inline int neededColumns(const Model& model, int i) {
  const VirtualBody& vb = model.vbodies[i];
  if (vb.parent >= 0) return kAllColumns;
  int cols = 0;
  for (int c = 0; c < 3; ++c) cols |= isAngularColumn(vb.type, c) ? kLeftColumns : kRightColumns;
  return cols;
}

// Motion transform of a parent acceleration to the child point: (ω̇, a + ω̇ × r).
inline Vector6d shiftMotion(const Vector6d& a, const Vector3d& r) {
  Vector6d out;
  out.head<3>() = a.head<3>();
  out.tail<3>() = a.tail<3>() + a.head<3>().cross(r);
  return out;
}

// D⁻¹ = s adj(D), s = 1 / det(D), for a symmetric 3 × 3 D: adj(D) does not wait for the division, so products by
// D⁻¹ can be formed as (· adj) s while it runs. Returns false when a pivot of D = L diag(d) Lᵀ is ≤ tol, i.e. D is
// not safely positive definite: with the leading principal minors m_k, d_k = m_k / m_{k−1}.
inline bool invertSymmetric3(const Matrix3d& D, double tol, Matrix3d& adj, double& s) {
  const double a = D(0, 0), b = D(1, 0), c = D(2, 0), d = D(1, 1), e = D(2, 1), f = D(2, 2);
  const double A = d * f - e * e, B = c * e - b * f, C = b * e - c * d;  // first column of adj(D)
  const double m2 = a * d - b * b, det = a * A + b * B + c * C;
  adj(0, 0) = A;
  adj(1, 0) = adj(0, 1) = B;
  adj(2, 0) = adj(0, 2) = C;
  adj(1, 1) = a * f - c * c;
  adj(2, 1) = adj(1, 2) = b * c - a * e;
  adj(2, 2) = m2;
  s = 1.0 / det;
  return !(a <= tol || m2 <= tol * a || det <= tol * m2);
}

// The blocks of Tᵀ Mt T, T = [−S(r), I] (v_P = v − r × ω for a point P at r from the reference point):
// a translational mass Mt at P seen about the reference point is [[TL, TR], [TRᵀ, Mt]] with TL = −S(r) Mt S(r)
// and TR = S(r) Mt. Mt = m I + Ma, where Ma is null for m I alone.
inline void addPointInertia(Matrix3d& TL, Matrix3d& TR, const Vector3d& r, double m, const Matrix3d* Ma) {
  if (!Ma) {  // −m S(r)² = m (|r|² I − r rᵀ), and S(r) written out
    const Vector3d mr = m * r;
    TL.noalias() -= mr * r.transpose();
    TL.diagonal().array() += mr.dot(r);
    TR(0, 1) -= mr.z();
    TR(0, 2) += mr.y();
    TR(1, 0) += mr.z();
    TR(1, 2) -= mr.x();
    TR(2, 0) -= mr.y();
    TR(2, 1) += mr.x();
    return;
  }
  const Matrix3d Mt = m * Matrix3d::Identity() + *Ma;
  Matrix3d SMt;  // S(r) Mt, column by column
  for (int j = 0; j < 3; ++j) SMt.col(j) = r.cross(Mt.col(j));
  TR += SMt;
  // −S(r) Mt S(r), row by row: −(row j of S(r) Mt) S(r) = r × (row j)
  for (int j = 0; j < 3; ++j) TL.row(j) += r.transpose().cross(SMt.row(j));
}

// M = [[A, B], [Bᵀ, C]] (block assignments: Eigen's comma initializer costs more here).
inline void setInertiaBlocks(Matrix6d& M, const Matrix3d& A, const Matrix3d& B, const Matrix3d& C) {
  M.topLeftCorner<3, 3>() = A;
  M.topRightCorner<3, 3>() = B;
  M.bottomLeftCorner<3, 3>() = B.transpose();
  M.bottomRightCorner<3, 3>() = C;
}

[[noreturn]] void throwCoordinateSingularity(const Model& model, int i, int comp, double t) {
  throwSingular(model, 3 * i + comp, t,
                std::string(vgcTypeName(model.vbodies[i].type)) +
                    " VGC at its coordinate singularity (|cos| < 1e-3); re-aim its `mount` so the motion stays away from it");
}

// Table 7.1 pass 2's D_i⁻¹, the locked coordinates of the joint made unit rows of D (q̈_c = 0, decoupled; their
// u_c zeroed). A joint with a free coordinate whose D is singular (or zero) throws, naming the coordinate of D's
// weakest direction; an all-locked joint never does.
// D⁻¹ = s adj (invertSymmetric3).
inline void invertJointInertia(const Model& model, int i, Matrix3d& D, Vector3d& u, Matrix3d& adj, double& s, double t) {
  const VirtualBody& vb = model.vbodies[i];
  double scale = 0.0;
  for (int c = 0; c < 3; ++c) scale = std::max(scale, std::abs(D(c, c)));
  for (int c = 0; c < 3; ++c)
    if (vb.locked[c]) {
      D(c, c) = scale > 0.0 ? scale : 1.0;
      u(c) = 0.0;
    }
  const bool all_locked = vb.locked[0] && vb.locked[1] && vb.locked[2];
  const bool invertible = invertSymmetric3(D, 1e-12 * scale, adj, s);
  if (!all_locked && (!invertible || scale == 0.0)) {
    int worst = 0;
    Eigen::SelfAdjointEigenSolver<Matrix3d> es(D);
    es.eigenvectors().col(0).cwiseAbs().maxCoeff(&worst);
    throwSingular(model, 3 * i + worst, t, "its joint inertia is singular (the subtree cannot resist motion of this coordinate)");
  }
}

// Table 7.1 for a model that is one cartesian root (a translating point mass, or rigid bodies that translate
// only): S_J = [0; R] with R = mount, ω = 0 and c_J = 0, so the tip-to-base pass has nothing to pass on and the
// base-to-tip pass has no a'_i: q̈ = D⁻¹ u with D = Rᵀ M_t R and u = τ − Rᵀ (f_bias − f_applied). M_t, the
// translational block of M_J, and f_bias, the force of the bias wrench (with ω = 0 the apparent mass's velocity
// terms alone), are summed here from the bodies as computeBodyInertias sums them, which evaluate() then skips. The
// same numbers as the general pass (the terms dropped are exact zeros); fills dyn.Dinv, dyn.u, dyn.A_J, dyn.qdd.
void computeAccelerations_CartesianRoot(const Model& model, Data& data, double t) {
  const VirtualBody& vb = model.vbodies[0];
  const Matrix63d& S = data.kin.S_J[0];
  auto& dy = data.dyn;
  Matrix3d Mt = Matrix3d::Zero();
  Vector3d f = Vector3d::Zero();
  for (int b : model.bodies_on[0]) {
    Mt.diagonal().array() += data.body.mass[b];
    const bool added = !isZeroTensor(data.body.added_mass[b]);
    if (added) Mt += rotateTensor(data.kin.R[0], data.body.added_mass[b]);
    if (added || !isZeroTensor(data.body.added_inertia[b])) f -= data.body.added_wrench[b].tail<3>();
  }
  f -= data.forces.wrench[0].tail<3>();  // p^A's force: the shift to J keeps it
  Matrix3d MS;                           // the linear rows of U = I^A S
  Vector3d& u = dy.u[0];
  for (int c = 0; c < 3; ++c) {
    MS.col(c).noalias() = Mt * S.col(c).tail<3>();
    u(c) = data.forces.tau(c) - S.col(c).tail<3>().dot(f);
  }
  Matrix3d D;  // D = S_Jᵀ U
  for (int c = 0; c < 3; ++c)
    for (int r = c; r < 3; ++r) D(r, c) = D(c, r) = S.col(r).tail<3>().dot(MS.col(c));
  Matrix3d adj;
  double s = 0.0;
  invertJointInertia(model, 0, D, u, adj, s, t);
  dy.Dinv[0] = s * adj;
  const Matrix3d& Dinv = dy.Dinv[0];
  const Vector3d qdd = Dinv * u;  // Table 7.1 pass 3 with a'_i = c_J = 0
  dy.A_J[0].head<3>().setZero();
  dy.A_J[0].tail<3>().noalias() = S.bottomRows<3>() * qdd;
  dy.qdd.head<3>() = qdd;
  for (int c = 0; c < 3; ++c)
    if (vb.locked[c]) dy.qdd(c) = 0.0;
}

}  // namespace

void updateBodyProperties(const Model& model, Data& data, const State& state) {
  auto& bd = data.body;
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    bd.mass[b] = model.bodies[b].mass;
    bd.added_mass[b] = model.bodies[b].added_mass;
    bd.added_inertia[b] = model.bodies[b].added_inertia;
  }
  updateCanopyInflation(model, data, state);
  addCanopyApparentMass(model, data, state);
  applyDeploymentMasses(model, data, state);
  updateCanopyContactSpheres(model, data, state);
}

namespace {

// (x, y, z) += a × b
inline void addCross(double& x, double& y, double& z, const Vector3d& a, const Vector3d& b) {
  x += a.y() * b.z() - a.z() * b.y();
  y += a.z() * b.x() - a.x() * b.z();
  z += a.x() * b.y() - a.y() * b.x();
}

// computeBodyInertias for the bodies of virtual body i when none has apparent mass (Mt = m I): the sums held in
// scalars and M_J stored once, in the pairs of elements that Eigen reads back (no 3 × 3 temporaries on the stack:
// a packet load across two narrower stores of them stalls store forwarding). The same sums as the general loop
// below: R J Rᵀ = Σ_k J_kk r_k r_kᵀ for a diagonal J (r_k the columns of R), the point mass as m (|r|² I − r rᵀ)
// and TR = S(Σ m r).
void computeRigidBodyInertia(const Model& model, Data& data, int i, Matrix6d& M_J, Vector6d& bias_out) {
  const auto& k = data.kin;
  const Matrix3d& R = k.R[i];
  const Vector3d& w = k.w[i];
  const Vector3d& r_h = k.r_h[i];
  double a00 = 0.0, a10 = 0.0, a20 = 0.0, a11 = 0.0, a21 = 0.0, a22 = 0.0;  // Jr + TL, lower triangle
  double hx = 0.0, hy = 0.0, hz = 0.0, mt = 0.0;                            // Σ m r about J, Σ m
  // The velocity-product inertia wrench about the origin, (n, f), in scalars too (as Eigen 3-vectors they stayed on
  // the stack, and the reads of their halves stalled).
  double nx = 0.0, ny = 0.0, nz = 0.0, fx = 0.0, fy = 0.0, fz = 0.0;
  for (int b : model.bodies_on[i]) {
    const RealBody& rb = model.bodies[b];
    const Matrix3d& J = rb.inertia;
    if (!isZeroTensor(J)) {
      Vector3d Jw;  // J ω in global axes
      if (isDiagonalTensor(J)) {
        for (int c = 0; c < 3; ++c) {
          const Vector3d rc = R.col(c);
          const double d = J(c, c);
          const Vector3d drc = d * rc;
          a00 += drc.x() * rc.x();
          a10 += drc.y() * rc.x();
          a20 += drc.z() * rc.x();
          a11 += drc.y() * rc.y();
          a21 += drc.z() * rc.y();
          a22 += drc.z() * rc.z();
        }
        const Vector3d wb = R.transpose() * w;
        Jw.noalias() = R * J.diagonal().cwiseProduct(wb);
      } else {
        const Matrix3d Jg = rotateTensor(R, J);
        a00 += Jg(0, 0);
        a10 += Jg(1, 0);
        a20 += Jg(2, 0);
        a11 += Jg(1, 1);
        a21 += Jg(2, 1);
        a22 += Jg(2, 2);
        Jw.noalias() = Jg * w;
      }
      addCross(nx, ny, nz, w, Jw);  // Eq. (8): the gyroscopic ω × (J ω)
    }
    const double m = data.body.mass[b];
    mt += m;
    const bool at_origin = rb.com.x() == 0.0 && rb.com.y() == 0.0 && rb.com.z() == 0.0;
    const Vector3d rc = at_origin ? Vector3d::Zero() : Vector3d(R * rb.com);
    const Vector3d r = rc + r_h;
    const Vector3d mr = m * r;
    const double rr = mr.dot(r);
    a00 += rr - mr.x() * r.x();
    a10 -= mr.y() * r.x();
    a20 -= mr.z() * r.x();
    a11 += rr - mr.y() * r.y();
    a21 -= mr.z() * r.y();
    a22 += rr - mr.z() * r.z();
    hx += mr.x();
    hy += mr.y();
    hz += mr.z();
    if (!at_origin) {  // Eq. (7) velocity term at P: m ω × (ω × r_c)
      const Vector3d fc = m * w.cross(w.cross(rc));
      addCross(nx, ny, nz, rc, fc);
      fx += fc.x();
      fy += fc.y();
      fz += fc.z();
    }
  }
  // M_J = [[Jr + TL, S(h)], [−S(h), m I]], column by column
  double* M = M_J.data();
  storePair(M + 0, a00, a10);
  storePair(M + 2, a20, 0.0);
  storePair(M + 4, -hz, hy);
  storePair(M + 6, a10, a11);
  storePair(M + 8, a21, hz);
  storePair(M + 10, 0.0, -hx);
  storePair(M + 12, a20, a21);
  storePair(M + 14, a22, -hy);
  storePair(M + 16, hx, 0.0);
  storePair(M + 18, 0.0, hz);
  storePair(M + 20, -hy, mt);
  storePair(M + 22, 0.0, 0.0);
  storePair(M + 24, -hz, 0.0);
  storePair(M + 26, hx, 0.0);
  storePair(M + 28, mt, 0.0);
  storePair(M + 30, hy, -hx);
  storePair(M + 32, 0.0, 0.0);
  storePair(M + 34, 0.0, mt);
  double* bias = bias_out.data();
  storePair(bias + 0, nx, ny);
  storePair(bias + 2, nz, fx);
  storePair(bias + 4, fy, fz);
}

// computeBodyInertias for virtual body i, into M_J and bias (data.dyn's, or the articulated pass's I^A, below).
void computeBodyInertia(const Model& model, Data& data, int i, Matrix6d& M_J, Vector6d& bias) {
  const auto& k = data.kin;
  {
    bool apparent = false;
    for (int b : model.bodies_on[i])
      apparent = apparent || !isZeroTensor(data.body.added_mass[b]) || !isZeroTensor(data.body.added_inertia[b]);
    if (!apparent) {
      computeRigidBodyInertia(model, data, i, M_J, bias);
      return;
    }
    const Matrix3d& R = k.R[i];
    const Vector3d& w = k.w[i];
    // M_J = Σ Tᵀ Mt T + diag(J + J_a, 0) = [[Jr + TL, TR], [TRᵀ, Mt]] about the joint point J_i (offsets
    // r_c + r_h), what the articulated recursion needs; the bias wrench about the origin.
    Matrix3d Jr = Matrix3d::Zero(), Mt = Matrix3d::Zero();
    Matrix3d TL_J = Matrix3d::Zero(), TR_J = Matrix3d::Zero();
    Vector3d n = Vector3d::Zero(), f = Vector3d::Zero();  // velocity-product inertia wrench about the origin
    for (int b : model.bodies_on[i]) {
      const RealBody& rb = model.bodies[b];
      const Vector3d rc = R * rb.com;
      if (!isZeroTensor(rb.inertia)) {
        const Matrix3d J = rotateTensor(R, rb.inertia);
        Jr += J;
        n += w.cross(J * w);  // Eq. (8): the gyroscopic ω × (J ω)
      }
      const double m = data.body.mass[b];
      const Matrix3d& added_mass = data.body.added_mass[b];
      const Matrix3d& added_inertia = data.body.added_inertia[b];
      if (!isZeroTensor(added_inertia)) Jr += rotateTensor(R, added_inertia);
      Matrix3d Ma;
      const bool added = !isZeroTensor(added_mass);
      if (added) Ma = rotateTensor(R, added_mass);
      addPointInertia(TL_J, TR_J, rc + k.r_h[i], m, added ? &Ma : nullptr);
      Mt.diagonal().array() += m;
      if (added) Mt += Ma;
      // Eq. (7) velocity term at P: Mt ω × (ω × r_c).
      const Vector3d wwr = w.cross(w.cross(rc));
      Vector3d fc = added ? Vector3d(m * wwr + Ma * wwr) : Vector3d(m * wwr);
      if (added || !isZeroTensor(added_inertia)) {  // the apparent mass's velocity terms, an inertia wrench −(M_v, F_v)
        const Vector6d& aw = data.body.added_wrench[b];
        fc -= aw.tail<3>();
        n -= aw.head<3>();
      }
      n += rc.cross(fc);
      f += fc;
    }
    setInertiaBlocks(M_J, Jr + TL_J, TR_J, Mt);
    bias.head<3>() = n;
    bias.tail<3>() = f;
  }
}

}  // namespace

void computeBodyInertias(const Model& model, Data& data) {
  for (int i = 0; i < model.numVirtualBodies(); ++i) computeBodyInertia(model, data, i, data.dyn.M_J[i], data.dyn.bias[i]);
}

void computeMassMatrixAndBias_Reference(const Model& model, Data& data) {
  const auto& k = data.kin;
  const auto& pd = data.partials;
  auto& dy = data.dyn;
  dy.lambda.setZero();
  dy.mu = data.forces.tau;
  for (int i = 0; i < model.numVirtualBodies(); ++i) {
    const auto& anc = model.ancestors[i];
    const Matrix3d& R = k.R[i];
    const Vector3d& w = k.w[i];
    for (int b : model.bodies_on[i]) {
      const RealBody& rb = model.bodies[b];
      const Vector3d rc = R * rb.com;
      const Matrix3d Mt = data.body.mass[b] * Matrix3d::Identity() + R * data.body.added_mass[b] * R.transpose();
      const Matrix3d J = R * rb.inertia * R.transpose();
      const Matrix3d Jr = J + R * data.body.added_inertia[b] * R.transpose();
      const Matrix3d Sc = skew(rc);
      const Vector3d etaP = k.eta[i] - Sc * k.sigma[i] + w.cross(w.cross(rc));
      const Vector6d& aw = data.body.added_wrench[b];                         // apparent mass: (M_v, F_v), KANE.md
      const Vector3d fIn = -Mt * etaP + aw.tail<3>();                         // Eq. (7) at q̈ = 0
      const Vector3d mIn = -Jr * k.sigma[i] - w.cross(J * w) + aw.head<3>();  // Eq. (8) at q̈ = 0
      for (int ja : anc) {
        const Matrix3d aj = pd.alpha[i].middleCols<3>(3 * ja) - Sc * pd.beta[i].middleCols<3>(3 * ja);
        const Matrix3d bj = pd.beta[i].middleCols<3>(3 * ja);
        dy.mu.segment<3>(3 * ja) += aj.transpose() * fIn + bj.transpose() * mIn;  // Eq. (12)
        for (int ka : anc) {
          if (ka > ja) break;
          const Matrix3d ak = pd.alpha[i].middleCols<3>(3 * ka) - Sc * pd.beta[i].middleCols<3>(3 * ka);
          const Matrix3d bk = pd.beta[i].middleCols<3>(3 * ka);
          const Matrix3d blk = aj.transpose() * Mt * ak + bj.transpose() * Jr * bk;  // Eq. (10)
          dy.lambda.block<3, 3>(3 * ja, 3 * ka) += blk;
          if (ka != ja) dy.lambda.block<3, 3>(3 * ka, 3 * ja) += blk.transpose();
        }
      }
    }
    // Eqs. (5)-(6): the applied wrench about the origin of i.
    const Vector6d& W = data.forces.wrench[i];
    for (int ja : anc)
      dy.mu.segment<3>(3 * ja) += pd.alpha[i].middleCols<3>(3 * ja).transpose() * W.tail<3>() +
                                  pd.beta[i].middleCols<3>(3 * ja).transpose() * W.head<3>();
  }
  for (int i = 0; i < model.numVirtualBodies(); ++i)
    for (int c = 0; c < 3; ++c)
      if (model.vbodies[i].locked[c]) {
        dy.lambda(3 * i + c, 3 * i + c) = 1.0;
        dy.mu(3 * i + c) = 0.0;
      }
}

void solveAccelerations_Reference(const Model& model, Data& data, double t) {
  auto& dy = data.dyn;
  dy.llt.compute(dy.lambda);
  if (dy.llt.info() != Eigen::Success) {
    int worst = 0;
    for (int r = 1; r < dy.lambda.rows(); ++r)
      if (dy.lambda(r, r) < dy.lambda(worst, worst)) worst = r;
    throwSingular(model, worst, t, "the mass matrix λ is not positive definite");
  }
  dy.qdd = dy.llt.solve(dy.mu);
}

namespace {

#if defined(__AVX512F__) && defined(__AVX512DQ__)  // _mm512_extractf64x2_pd is AVX-512DQ
// Table 7.1 pass 2 for one joint with the 6-vectors (the columns of I^A, U, K, I^a; p^A, p^a) held in 512-bit
// registers, lanes 6 and 7 zero: Eigen does a Vector6d in three 128-bit packets (it picks the widest packet that
// divides 6), so the 6 × 6 products took three times the instructions. The same sums as the Eigen loop below
// (runArticulatedPasses), to round-off (the order of the multiply-adds differs).
namespace wide {

using V = __m512d;
inline V load6(const double* p) { return _mm512_maskz_loadu_pd(0x3F, p); }
inline void store6(double* p, V v) { _mm512_mask_storeu_pd(p, 0x3F, v); }
inline V broadcast(double a) { return _mm512_set1_pd(a); }
// p[0..5] += v's lanes 0-5, in the pairs (0, 1), (2, 3), (4, 5): a masked 512-bit store followed by a load of the
// next column (48 bytes on, inside the store's 64) stalls store forwarding, and siblings add into the same parent.
inline void addTo(double* p, V v) {
  _mm_storeu_pd(p, _mm_add_pd(_mm_loadu_pd(p), _mm512_castpd512_pd128(v)));
  _mm_storeu_pd(p + 2, _mm_add_pd(_mm_loadu_pd(p + 2), _mm512_extractf64x2_pd(v, 1)));
  _mm_storeu_pd(p + 4, _mm_add_pd(_mm_loadu_pd(p + 4), _mm512_extractf64x2_pd(v, 2)));
}

// w + (r × f, 0) for w = (n, f): a wrench about the child point moved to the parent point; ra = (r_y, r_z, r_x, 0, …),
// rb = (r_z, r_x, r_y, 0, …).
inline V shiftWrench(V w, V ra, V rb) {
  const __m512i za = _mm512_set_epi64(7, 7, 7, 7, 7, 4, 3, 5);  // (f_z, f_x, f_y, 0, …)
  const __m512i zb = _mm512_set_epi64(7, 7, 7, 7, 7, 3, 5, 4);  // (f_y, f_z, f_x, 0, …)
  return _mm512_add_pd(w, _mm512_fmsub_pd(_mm512_permutexvar_pd(za, w), ra, _mm512_mul_pd(_mm512_permutexvar_pd(zb, w), rb)));
}

// One joint of type T (a template, so that the halves are constants and the columns stay in registers).
template <VgcType T>
void articulatedStep(const Model& model, Data& data, int i, double t) {
  const auto& k = data.kin;
  auto& dy = data.dyn;
  const VirtualBody& vb = model.vbodies[i];
  const Matrix63d& S = k.S_J[i];
  const double* Ia = dy.Ia[i].data();
  Vector3d& u = dy.u[i];
  constexpr int half[3] = {isAngularColumn(T, 0) ? 0 : 3, isAngularColumn(T, 1) ? 0 : 3,
                           isAngularColumn(T, 2) ? 0 : 3};  // first row of the non-zero half of each column of S_J
  V I[6];
  for (int j = 0; j < 6; ++j) I[j] = load6(Ia + 6 * j);
  V Uz[3];
  alignas(64) double ub[3][8];   // U's columns, for the scalars
  for (int c = 0; c < 3; ++c) {  // Table 7.1 pass 2: U_i = I^A_i S_i;  u_i = τ_i − S_iᵀ p^A_i
    const int h = half[c];
    Uz[c] = _mm512_fmadd_pd(I[h + 2], broadcast(S(h + 2, c)),
                            _mm512_fmadd_pd(I[h + 1], broadcast(S(h + 1, c)), _mm512_mul_pd(I[h], broadcast(S(h, c)))));
    _mm512_store_pd(ub[c], Uz[c]);
    store6(dy.U[i].col(c).data(), Uz[c]);
    u(c) = data.forces.tau(3 * i + c) - S.col(c).segment<3>(h).dot(dy.pa[i].segment<3>(h));
  }
  Matrix3d D;  // Table 7.1 pass 2: D_i = S_iᵀ U_i
  for (int c = 0; c < 3; ++c)
    for (int r = c; r < 3; ++r) {
      const int h = half[r];
      D(r, c) = D(c, r) = S(h, r) * ub[c][h] + S(h + 1, r) * ub[c][h + 1] + S(h + 2, r) * ub[c][h + 2];
    }
  Matrix3d adj;  // D⁻¹ = s adj
  double s = 0.0;
  invertJointInertia(model, i, D, u, adj, s, t);
  dy.Dinv[i] = s * adj;
  const int par = vb.parent;
  if (par < 0) return;
  // Table 7.1 pass 2, if λ(i) ≠ 0: I^a = I^A_i − U_i D_i⁻¹ U_iᵀ;  p^a = p^A_i + I^a c_i + U_i D_i⁻¹ u_i
  const V sz = broadcast(s);
  V Kz[3];  // K = U D⁻¹ = (U adj) s
  for (int c = 0; c < 3; ++c)
    Kz[c] =
        _mm512_mul_pd(_mm512_fmadd_pd(Uz[2], broadcast(adj(2, c)),
                                      _mm512_fmadd_pd(Uz[1], broadcast(adj(1, c)), _mm512_mul_pd(Uz[0], broadcast(adj(0, c))))),
                      sz);
  // A free spherical joint (S_J = [W; 0], W invertible) passes on no moment about J: I^a = [[0, 0], [0, C − Bᵀ A⁻¹ B]]
  // for I^A = [[A, B], [Bᵀ, C]].
  const bool spherical = T == VgcType::Euler && !vb.locked[0] && !vb.locked[1] && !vb.locked[2];
  const int first = spherical ? 3 : 0;
  V Y[6];  // the columns of I^a
  V pz = load6(dy.pa[i].data());
  for (int c = 0; c < 3; ++c) pz = _mm512_fmadd_pd(Kz[c], broadcast(u(c)), pz);
  const Vector6d& cJ = k.c_J[i];
  for (int j = 0; j < 6; ++j) {
    if (j < first) {
      Y[j] = _mm512_setzero_pd();
      continue;
    }
    V y = _mm512_fnmadd_pd(Kz[0], broadcast(ub[0][j]), I[j]);
    y = _mm512_fnmadd_pd(Kz[1], broadcast(ub[1][j]), y);
    y = _mm512_fnmadd_pd(Kz[2], broadcast(ub[2][j]), y);
    if (spherical) y = _mm512_maskz_mov_pd(0x38, y);
    Y[j] = y;
    pz = _mm512_fmadd_pd(y, broadcast(cJ(j)), pz);
  }
  // Table 7.1 pass 2: I^A_λ(i) += λX_i* I^a iX_λ(i), p^A_λ(i) += λX_i* p^a (addShiftedInertia, addShiftedWrench)
  const Vector3d r = k.r_a[i] + k.r_h[par];
  const V ra = _mm512_set_pd(0.0, 0.0, 0.0, 0.0, 0.0, r.x(), r.z(), r.y());
  const V rb = _mm512_set_pd(0.0, 0.0, 0.0, 0.0, 0.0, r.y(), r.x(), r.z());
  double* P = dy.Ia[par].data();
  const int cols = neededColumns(model, par);
  if (cols & kLeftColumns) {
    V col[3];  // the left columns of I^a X
    col[0] = _mm512_fnmadd_pd(broadcast(r.z()), Y[4], _mm512_fmadd_pd(broadcast(r.y()), Y[5], Y[0]));
    col[1] = _mm512_fnmadd_pd(broadcast(r.x()), Y[5], _mm512_fmadd_pd(broadcast(r.z()), Y[3], Y[1]));
    col[2] = _mm512_fnmadd_pd(broadcast(r.y()), Y[3], _mm512_fmadd_pd(broadcast(r.x()), Y[4], Y[2]));
    for (int j = 0; j < 3; ++j) addTo(P + 6 * j, shiftWrench(col[j], ra, rb));
  }
  if (cols & kRightColumns)
    for (int j = 3; j < 6; ++j) addTo(P + 6 * j, shiftWrench(Y[j], ra, rb));
  double* pp = dy.pa[par].data();
  addTo(pp, shiftWrench(pz, ra, rb));
}

void articulatedStep(const Model& model, Data& data, int i, double t) {
  switch (model.vbodies[i].type) {
    case VgcType::Cable:
      articulatedStep<VgcType::Cable>(model, data, i, t);
      break;
    case VgcType::Euler:
      articulatedStep<VgcType::Euler>(model, data, i, t);
      break;
    case VgcType::Cartesian:
      articulatedStep<VgcType::Cartesian>(model, data, i, t);
      break;
  }
}

// Table 7.1 pass 3 with the 6-vectors in 512-bit registers; the joints' accelerations kept in Aw too (full-width
// stores, which forward to the children's loads). For up to kMaxBodies virtual bodies.
constexpr int kMaxBodies = 64;
void accelerations(const Model& model, Data& data) {
  const auto& k = data.kin;
  auto& dy = data.dyn;
  const int n = model.numVirtualBodies();
  V Aw[kMaxBodies];
  const __m512i za = _mm512_set_epi64(7, 7, 0, 2, 1, 7, 7, 7);  // lanes 3-5: (ω̇_y, ω̇_z, ω̇_x)
  const __m512i zb = _mm512_set_epi64(7, 7, 1, 0, 2, 7, 7, 7);  // lanes 3-5: (ω̇_z, ω̇_x, ω̇_y)
  for (int i = 0; i < n; ++i) {
    const int par = model.vbodies[i].parent;
    V a = load6(k.c_J[i].data());  // Table 7.1 pass 3: a'_i = iX_λ(i) a_λ(i) + c_i (a_0 = 0: gravity is a force here)
    if (par >= 0) {                // (ω̇, a + ω̇ × r)
      const Vector3d r = k.r_a[i] + k.r_h[par];
      const V qa = _mm512_set_pd(0.0, 0.0, r.y(), r.x(), r.z(), 0.0, 0.0, 0.0);
      const V qb = _mm512_set_pd(0.0, 0.0, r.x(), r.z(), r.y(), 0.0, 0.0, 0.0);
      const V ap = Aw[par];
      a = _mm512_add_pd(a, _mm512_add_pd(ap, _mm512_fmsub_pd(_mm512_permutexvar_pd(za, ap), qa,
                                                             _mm512_mul_pd(_mm512_permutexvar_pd(zb, ap), qb))));
    }
    const double* U = dy.U[i].data();
    Vector3d rhs;
    for (int c = 0; c < 3; ++c) rhs(c) = dy.u[i](c) - _mm512_reduce_add_pd(_mm512_mul_pd(load6(U + 6 * c), a));
    const Vector3d qdd = dy.Dinv[i] * rhs;  // Table 7.1 pass 3: q̈_i = D_i⁻¹ (u_i − U_iᵀ a'_i)
    const double* S = k.S_J[i].data();      // Table 7.1 pass 3: a_i = a'_i + S_i q̈_i
    for (int c = 0; c < 3; ++c) a = _mm512_fmadd_pd(load6(S + 6 * c), broadcast(qdd(c)), a);
    Aw[i] = a;
    store6(dy.A_J[i].data(), a);
    dy.qdd.segment<3>(3 * i) = qdd;
  }
}

}  // namespace wide
#endif

// Table 7.1 passes 2 and 3, from I^A_i = I_i and p^A_i in dy.Ia, dy.pa (computeAccelerations_Articulated,
// initArticulatedFromBodies).
void runArticulatedPasses(const Model& model, Data& data, double t) {
  const auto& k = data.kin;
  auto& dy = data.dyn;
  const int n = model.numVirtualBodies();
  for (int i = n - 1; i >= 0; --i) {               // articulatedInertias_TipToBase: Table 7.1 pass 2
#if defined(__AVX512F__) && defined(__AVX512DQ__)  // _mm512_extractf64x2_pd is AVX-512DQ
    wide::articulatedStep(model, data, i, t);
    continue;
#endif
    const VirtualBody& vb = model.vbodies[i];
    const Matrix63d& S = k.S_J[i];
    const Matrix6d& Ia = dy.Ia[i];
    const Vector6d& pa = dy.pa[i];
    Matrix63d& U = dy.U[i];
    Vector3d& u = dy.u[i];
    int half[3];  // first row of the non-zero half of each column of S_J: 0 angular, 3 linear
    for (int c = 0; c < 3; ++c) half[c] = isAngularColumn(vb.type, c) ? 0 : 3;
    Vector6d Uc[3];                // the columns of U, read from here rather than from U just stored (a 3-vector
                                   // across two stored packets stalls store forwarding)
    for (int c = 0; c < 3; ++c) {  // Table 7.1 pass 2: U_i = I^A_i S_i;  u_i = τ_i − S_iᵀ p^A_i
      const auto s = S.col(c).segment<3>(half[c]);
      Uc[c].noalias() = Ia.middleCols<3>(half[c]) * s;
      u(c) = data.forces.tau(3 * i + c) - s.dot(pa.segment<3>(half[c]));
    }
    Matrix3d D;  // Table 7.1 pass 2: D_i = S_iᵀ U_i
    for (int c = 0; c < 3; ++c)
      for (int r = c; r < 3; ++r) D(r, c) = D(c, r) = S.col(r).segment<3>(half[r]).dot(Uc[c].segment<3>(half[r]));
    for (int c = 0; c < 3; ++c) U.col(c) = Uc[c];
    Matrix3d adj;  // D⁻¹ = s adj
    double s = 0.0;
    invertJointInertia(model, i, D, u, adj, s, t);
    dy.Dinv[i] = s * adj;
    const int par = vb.parent;
    if (par < 0) continue;
    // What the subtree passes on through the joint: Iaa = Ia − U D⁻¹ Uᵀ, paa = pa + Iaa c + U D⁻¹ u.
    // Table 7.1 pass 2, if λ(i) ≠ 0: I^a = I^A_i − U_i D_i⁻¹ U_iᵀ;  p^a = p^A_i + I^a c_i + U_i D_i⁻¹ u_i
    const Vector3d r = k.r_a[i] + k.r_h[par];
    const int cols = neededColumns(model, par);  // of I^A_λ(i)
    Vector6d paa = pa;
    if (vb.type == VgcType::Euler && !vb.locked[0] && !vb.locked[1] && !vb.locked[2]) {
      // A free spherical joint (S_J = [W; 0], W invertible) passes on no moment about J:
      // Iaa = [[0, 0], [0, C − Bᵀ A⁻¹ B]] for Ia = [[A, B], [Bᵀ, C]], so only K's bottom rows are needed, and
      // K u = U (D⁻¹ u), Iaa c = (0, C' c_v).
      Matrix3d Kb;  // the bottom rows of U D⁻¹ = (U adj) s
      Kb.noalias() = U.bottomRows<3>() * adj;
      Kb *= s;
      Vector3d Cc[3];  // the columns of C' = C − Bᵀ A⁻¹ B
      for (int j = 0; j < 3; ++j) Cc[j] = Ia.col(3 + j).tail<3>() - Kb * U.row(3 + j).transpose();
      const Vector3d Du = s * (adj * u);
      paa.noalias() += U * Du;
      paa.tail<3>() += Cc[0] * k.c_J[i][3] + Cc[1] * k.c_J[i][4] + Cc[2] * k.c_J[i][5];
      if (cols == kRightColumns) {  // a cartesian root reads I^A's right columns only: (r × C'_j, C'_j)
        for (int j = 0; j < 3; ++j) addShiftedForce(dy.Ia[par].col(3 + j), Cc[j], r);
      } else {
        Matrix6d Iaa;  // its columns stored in the pairs that addShiftedInertia reads back
        Iaa.leftCols<3>().setZero();
        for (int j = 0; j < 3; ++j) {
          double* col = Iaa.col(3 + j).data();
          storePair(col, 0.0, 0.0);
          storePair(col + 2, 0.0, Cc[j].x());
          storePair(col + 4, Cc[j].y(), Cc[j].z());
        }
        addShiftedInertia(dy.Ia[par], Iaa, r, cols);
      }
    } else {
      Matrix63d K;  // U D⁻¹ = (U adj) s
      K.noalias() = U * adj;
      K *= s;
      Matrix6d Iaa;
      for (int j = 0; j < 6; ++j) Iaa.col(j).noalias() = Ia.col(j) - K * U.row(j).transpose();
      paa.noalias() += K * u;
      paa.noalias() += Iaa * k.c_J[i];
      addShiftedInertia(dy.Ia[par], Iaa, r, cols);  // Table 7.1 pass 2: I^A_λ(i) += λX_i* I^a iX_λ(i)
    }
    addShiftedWrench(dy.pa[par], paa, r);  // Table 7.1 pass 2: p^A_λ(i) += λX_i* p^a
  }
#if defined(__AVX512F__) && defined(__AVX512DQ__)  // _mm512_extractf64x2_pd is AVX-512DQ
  if (n <= wide::kMaxBodies) {
    wide::accelerations(model, data);
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c)
        if (model.vbodies[i].locked[c]) dy.qdd(3 * i + c) = 0.0;
    return;
  }
#endif
  for (int i = 0; i < n; ++i) {  // accelerations_BaseToTip: Table 7.1 pass 3
    const int par = model.vbodies[i].parent;
    Vector6d a = k.c_J[i];  // Table 7.1 pass 3: a'_i = iX_λ(i) a_λ(i) + c_i (a_0 = 0: gravity is a force here)
    if (par >= 0) addShiftedMotion(a, dy.A_J[par], k.r_a[i] + k.r_h[par]);
    Vector3d rhs = dy.u[i];
    rhs.noalias() -= dy.U[i].transpose() * a;
    const Vector3d qdd = dy.Dinv[i] * rhs;  // Table 7.1 pass 3: q̈_i = D_i⁻¹ (u_i − U_iᵀ a'_i)
    a.noalias() += k.S_J[i] * qdd;          // Table 7.1 pass 3: a_i = a'_i + S_i q̈_i
    dy.A_J[i] = a;
    dy.qdd.segment<3>(3 * i) = qdd;
  }
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c)
      if (model.vbodies[i].locked[c]) dy.qdd(3 * i + c) = 0.0;
}

// Table 7.1 pass 1's last two lines with computeBodyInertias fused in: I^A_i = I_i computed straight into dy.Ia (no
// copy of dy.M_J, which stays as it was), p^A_i = v_i ×* I_i v_i − f^x_i (bias − applied, moved to J_i).
void initArticulatedFromBodies(const Model& model, Data& data) {
  const auto& k = data.kin;
  auto& dy = data.dyn;
  for (int i = 0; i < model.numVirtualBodies(); ++i) {
    Vector6d bias;
    computeBodyInertia(model, data, i, dy.Ia[i], bias);
    setShiftedWrench(dy.pa[i], bias - data.forces.wrench[i], k.r_h[i]);
  }
}

}  // namespace

void computeAccelerations_Articulated(const Model& model, Data& data, double t) {
  const auto& k = data.kin;
  auto& dy = data.dyn;
  const int n = model.numVirtualBodies();
  if (n == 1 && model.vbodies[0].type == VgcType::Cartesian) {  // one translating frame: no recursion to run
    computeAccelerations_CartesianRoot(model, data, t);
    return;
  }
  // Everything about the joint points J_i = p_i − r_h, where each column of S_J is purely angular or purely
  // linear; a child's J is r_a + r_h(parent) from its parent's. Featherstone, Rigid Body Dynamics Algorithms,
  // §7.3, Table 7.1: pass 1's v_i, c_i are the kinematics' (S_J, c_J); its last two lines are this loop.
  for (int i = 0; i < n; ++i) {  // initArticulated_BaseToTip (any order: no recursion)
    // Table 7.1 pass 1: I^A_i = I_i;  p^A_i = v_i ×* I_i v_i − f^x_i (bias − applied, moved to J_i)
    dy.Ia[i] = dy.M_J[i];
    setShiftedWrench(dy.pa[i], dy.bias[i] - data.forces.wrench[i], k.r_h[i]);
  }
  runArticulatedPasses(model, data, t);
}

void checkCoordinateSingularities(const Model& model, const State& state) {
  if (const auto s = findCoordinateSingularity(model, state.q))
    throwCoordinateSingularity(model, s->vbody, s->component, state.t);
}

void evaluate(const Model& model, Data& data, const State& state, Solver solver) {
  // The singularity check of checkCoordinateSingularities, from the cosines the kinematics computed anyway
  // (the kinematics stay finite at a singularity; nothing else runs before the check).
  computeKinematics_BaseToTip(model, data, state);
  for (int i = 0; i < model.numVirtualBodies(); ++i) {
    const int comp = findSingularComponent(model.vbodies[i], data.kin.cos_singular[i]);
    if (comp >= 0) throwCoordinateSingularity(model, i, comp, state.t);
  }
  updateBodyProperties(model, data, state);
  computeForces(model, data, state);
  computeApparentMassTerms(model, data, state);
  switch (solver) {
    case Solver::Articulated:
      // One cartesian root: the special case sums the translational inertia itself. Otherwise the inertias go
      // straight into the recursion's I^A, p^A (data.dyn.M_J, bias are not written: the reference never reads them,
      // computeInverseDynamics computes them itself).
      if (model.numVirtualBodies() == 1 && model.vbodies[0].type == VgcType::Cartesian) {
        computeAccelerations_CartesianRoot(model, data, state.t);
      } else {
        initArticulatedFromBodies(model, data);
        runArticulatedPasses(model, data, state.t);
      }
      break;
    case Solver::Reference:
      computePartials_BaseToTip(model, data);
      computeMassMatrixAndBias_Reference(model, data);
      solveAccelerations_Reference(model, data, state.t);
      break;
  }
}

Eigen::VectorXd computeInverseDynamics(const Model& model, Data& data, const Eigen::VectorXd& qdd) {
  computeOriginKinematics(model, data);
  computeBodyInertias(model, data);
  const auto& k = data.kin;
  auto& dy = data.dyn;
  const int n = model.numVirtualBodies();
  std::vector<Vector6d> f(n);
  for (int i = 0; i < n; ++i) {
    const int par = model.vbodies[i].parent;
    Vector6d a = k.c[i];
    if (par >= 0) a += shiftMotion(dy.A[par], k.r_a[i] + k.r_h[i]);
    dy.A[i] = a + k.S[i] * qdd.segment<3>(3 * i);
    Matrix6d M = Matrix6d::Zero();  // the inertia about the origin: M_J moved from J_i = p_i − r_h to p_i
    addShiftedInertia(M, dy.M_J[i], -k.r_h[i]);
    f[i] = M * dy.A[i] + dy.bias[i] - data.forces.wrench[i];
  }
  Eigen::VectorXd tau(3 * n);
  for (int i = n - 1; i >= 0; --i) {
    tau.segment<3>(3 * i) = k.S[i].transpose() * f[i] - data.forces.tau.segment<3>(3 * i);
    const int par = model.vbodies[i].parent;
    if (par >= 0) f[par] += shiftWrench(f[i], k.r_a[i] + k.r_h[i]);
  }
  return tau;
}

double computeKineticEnergy(const Model& model, const Data& data) {
  const auto& k = data.kin;
  double e = 0.0;
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    const RealBody& rb = model.bodies[b];
    const Matrix3d& R = k.R[rb.vbody];
    const Vector3d& w = k.w[rb.vbody];
    const Vector3d vP = k.v[rb.vbody] + w.cross(R * rb.com);
    const Matrix3d Mt = data.body.mass[b] * Matrix3d::Identity() + R * data.body.added_mass[b] * R.transpose();
    const Matrix3d Jr = R * (rb.inertia + data.body.added_inertia[b]) * R.transpose();
    e += 0.5 * vP.dot(Mt * vP) + 0.5 * w.dot(Jr * w);
  }
  return e;
}

Vector3d computeLinearMomentum(const Model& model, const Data& data) {
  const auto& k = data.kin;
  Vector3d L = Vector3d::Zero();
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    const RealBody& rb = model.bodies[b];
    L += data.body.mass[b] * (k.v[rb.vbody] + k.w[rb.vbody].cross(k.R[rb.vbody] * rb.com));
  }
  return L;
}

Vector3d computeAngularMomentum(const Model& model, const Data& data, const Vector3d& about) {
  const auto& k = data.kin;
  Vector3d H = Vector3d::Zero();
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    const RealBody& rb = model.bodies[b];
    const Matrix3d& R = k.R[rb.vbody];
    const Vector3d rc = R * rb.com;
    const Vector3d vP = k.v[rb.vbody] + k.w[rb.vbody].cross(rc);
    H += (k.p[rb.vbody] + rc - about).cross(data.body.mass[b] * vP) + R * rb.inertia * R.transpose() * k.w[rb.vbody];
  }
  return H;
}

}  // namespace ppsim
