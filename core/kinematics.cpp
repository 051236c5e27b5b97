#include "core/kinematics.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

namespace ppsim {

namespace {

struct SinCos {
  double s, c;
};

// Cody-Waite reduction a = k π/2 + r with |r| ≤ π/4 (findSinCos, findSinCosMany).
constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;
constexpr double kPio2Hi = 0x1.921fb544p+0;        // π/2 to 33 bits, so that k · kPio2Hi is exact
constexpr double kPio2Lo = 0x1.0b4611a626331p-34;  // π/2 − kPio2Hi
constexpr double kRound = 0x1.8p52;                // adding and subtracting it rounds to an integer

// sin r and cos r for |r| ≤ π/4: their Taylor series (the first omitted terms, r¹⁷/17! and r¹⁸/18!, are below
// 5e-17).
inline SinCos findReducedSinCos(double r) {
  const double z = r * r;
  const double s =
      r + r * z *
              (-1.0 / 6 +
               z * (1.0 / 120 +
                    z * (-1.0 / 5040 +
                         z * (1.0 / 362880 + z * (-1.0 / 39916800 + z * (1.0 / 6227020800 + z * (-1.0 / 1307674368000.0)))))));
  const double c =
      1.0 - 0.5 * z +
      z * z *
          (1.0 / 24 +
           z * (-1.0 / 720 +
                z * (1.0 / 40320 +
                     z * (-1.0 / 3628800 + z * (1.0 / 479001600 + z * (-1.0 / 87178291200.0 + z * (1.0 / 20922789888000.0)))))));
  return {s, c};
}

// sin and cos of one angle [rad], as std::sin and std::cos to within an ulp or two: glibc's sincos saves and
// restores the floating-point environment on every call, and a joint costs two or three of them. The reduction
// above, then findReducedSinCos. Large |a| and NaN go to std::sin and std::cos.
inline SinCos findSinCos(double a) {
  if (!(std::abs(a) < 1e5)) return {std::sin(a), std::cos(a)};
  const double k = (a * kTwoOverPi + kRound) - kRound;
  const SinCos sc = findReducedSinCos((a - k * kPio2Hi) - k * kPio2Lo);
  switch (static_cast<long long>(k) & 3) {  // the quadrant: sin, cos of a = k π/2 + r
    case 0:
      return {sc.s, sc.c};
    case 1:
      return {sc.c, -sc.s};
    case 2:
      return {-sc.s, -sc.c};
    default:
      return {-sc.c, sc.s};
  }
}

// findSinCos of m angles, the same numbers, in a loop without branches that the compiler vectorizes: the quadrant is
// read from the low bits of a · 2/π + kRound (its last mantissa bits are those of k, which is an integer below 2^51),
// and the sines and cosines are swapped and negated by selects. Angles outside |a| < 1e5 (and NaN) are redone by
// findSinCos.
inline void findSinCosMany(const double* a, int m, double* sn, double* cs) {
  int outside = 0;
  for (int j = 0; j < m; ++j) {
    const double x = a[j];
    const double t = x * kTwoOverPi + kRound;
    const double k = t - kRound;
    const std::uint64_t quadrant = std::bit_cast<std::uint64_t>(t);
    const SinCos sc = findReducedSinCos((x - k * kPio2Hi) - k * kPio2Lo);
    const bool odd = (quadrant & 1) != 0;
    const double s1 = odd ? sc.c : sc.s, c1 = odd ? sc.s : sc.c;
    sn[j] = (quadrant & 2) != 0 ? -s1 : s1;
    cs[j] = ((quadrant + 1) & 2) != 0 ? -c1 : c1;
    outside += std::abs(x) < 1e5 ? 0 : 1;
  }
  if (outside)
    for (int j = 0; j < m; ++j)
      if (!(std::abs(a[j]) < 1e5)) {
        const SinCos sc = findSinCos(a[j]);
        sn[j] = sc.s;
        cs[j] = sc.c;
      }
}

// Exact test: a mount left at its default costs no 3 × 3 product.
inline bool isIdentity(const Matrix3d& m) { return (m.array() == Matrix3d::Identity().array()).all(); }

// The sines and cosines of a joint's angles (findJointSinCos): sc[c] for angle q[c]; (0, 1) for a length.
struct JointSinCos {
  SinCos sc[3];
};

inline JointSinCos findJointSinCos(VgcType type, const double* q) {
  JointSinCos j;  // each entry set once
  switch (type) {
    case VgcType::Cable:
      j.sc[0] = findSinCos(q[0]);
      j.sc[1] = {0.0, 1.0};
      j.sc[2] = findSinCos(q[2]);
      break;
    case VgcType::Euler:
      for (int c = 0; c < 3; ++c) j.sc[c] = findSinCos(q[c]);
      break;
    case VgcType::Cartesian:
      for (int c = 0; c < 3; ++c) j.sc[c] = {0.0, 1.0};
      break;
  }
  return j;
}

// Table 2 for one virtual body; also the cosine that vanishes at its coordinate singularity.
inline JointTerms computeJointTermsAndSingularCos(const VirtualBody& vb, const Vector3d& q, const Vector3d& qd,
                                                  const JointSinCos& jsc, double& cos_singular) {
  JointTerms j;
  cos_singular = 1.0;
  switch (vb.type) {
    case VgcType::Cable: {  // q = (γ, d, ϑ), R_J = Rz(ϑ)Rx(γ), h = (0, d, 0)
      const auto [sg, cg] = jsc.sc[0];
      const auto [st, ct] = jsc.sc[2];
      j.RJ << ct, -st * cg, st * sg, st, ct * cg, -ct * sg, 0, sg, cg;
      j.h = Vector3d(0.0, q[1], 0.0);
      j.HO << 1, 0, 0, 0, 0, sg, 0, 0, cg;
      j.Hh << 0, 0, 0, 0, 1, 0, 0, 0, 0;
      j.dHO << 0, 0, 0, 0, 0, cg * qd[0], 0, 0, -sg * qd[0];
      cos_singular = cg;
      break;
    }
    case VgcType::Euler: {  // q = (γ, φ, ϑ), R_J = Ry(φ)Rz(ϑ)Rx(γ), h = 0
      const auto [sg, cg] = jsc.sc[0];
      const auto [sp, cp] = jsc.sc[1];
      const auto [st, ct] = jsc.sc[2];
      const double gd = qd[0], td = qd[2];
      // Ry(φ)Rz(ϑ) = [[cφ cϑ, −cφ sϑ, sφ], [sϑ, cϑ, 0], [−sφ cϑ, sφ sϑ, cφ]], then · Rx(γ)
      j.RJ << cp * ct, -cp * st * cg + sp * sg, cp * st * sg + sp * cg,  //
          st, ct * cg, -ct * sg,                                         //
          -sp * ct, sp * st * cg + cp * sg, -sp * st * sg + cp * cg;
      j.h.setZero();
      j.HO << 1, st, 0, 0, ct * cg, sg, 0, -ct * sg, cg;
      j.Hh.setZero();
      j.dHO << 0, ct * td, 0, 0, -st * td * cg - ct * sg * gd, cg * gd, 0, st * td * sg - ct * cg * gd, -sg * gd;
      cos_singular = ct;
      break;
    }
    case VgcType::Cartesian: {  // q = (x, y, z), R_J = I, h = q
      j.RJ.setIdentity();
      j.h = q;
      j.HO.setZero();
      j.Hh.setIdentity();
      j.dHO.setZero();
      break;
    }
  }
  if (!isIdentity(vb.mount)) j.RJ = vb.mount * j.RJ;
  for (int k = 0; k < 3; ++k)
    if (vb.locked[k]) {
      j.HO.col(k).setZero();
      j.Hh.col(k).setZero();
      j.dHO.col(k).setZero();
    }
  return j;
}

}  // namespace

JointTerms computeJointTerms(const VirtualBody& vb, const Vector3d& q, const Vector3d& qd) {
  double cos_singular = 1.0;
  return computeJointTermsAndSingularCos(vb, q, qd, findJointSinCos(vb.type, q.data()), cos_singular);
}

namespace {

// The motion of a joint relative to its parent, in global axes: R H^Ω q̇, R (dH^Ω/dt) q̇, R h and R H^h q̇.
struct RelativeMotion {
  Vector3d w = Vector3d::Zero(), dw = Vector3d::Zero(), rh = Vector3d::Zero(), v = Vector3d::Zero();
};

// RelativeMotion of an euler VGC (h = 0): R H^Ω q̇ and R (dH^Ω/dt) q̇. The cable and cartesian VGCs write
// Table 2 out below (no JointTerms, no 3 × 3 products).
inline RelativeMotion findEulerRelativeMotion(const Matrix3d& R, const JointTerms& jt, const Vector3d& qd) {
  RelativeMotion m;
  m.w.noalias() = R * (jt.HO * qd);
  m.dw.noalias() = R * (jt.dHO * qd);
  return m;
}

// The motion subspace at the joint point, S_J = [R H^Ω; R H^h], for an euler VGC: [R H^Ω; 0]; a locked column is
// zero in H^Ω, hence in S_J.
inline void computeEulerMotionSubspace(const Matrix3d& R, const JointTerms& jt, Matrix63d& SJ) {
  SJ.topRows<3>().noalias() = R * jt.HO;
  SJ.bottomRows<3>().setZero();
}

// The cable VGC's terms from Table 2 written out, R_J = Rz(ϑ) Rx(γ), h = d e_y: the columns of R = R_p M R_J as two
// plane rotations of those of B = R_p M (R_p M Rz(ϑ) = [c_ϑ b₀ + s_ϑ b₁, −s_ϑ b₀ + c_ϑ b₁, b₂], then Rx(γ) turns
// the last two); H^Ω q̇ = (γ̇, sin γ ϑ̇, cos γ ϑ̇), (dH^Ω/dt) q̇ = γ̇ ϑ̇ (0, cos γ, −sin γ); S_J = [[R e_x, 0,
// R (0, sin γ, cos γ)], [0, R e_y, 0]]. With q̇ zeroed where locked, a locked column's terms vanish as with its zeroed
// H^Ω, H^h; its column of S_J is zeroed. The columns stay in registers until stored (reading back a matrix just
// stored by parts stalls store forwarding).
inline RelativeMotion computeCableJoint(const VirtualBody& vb, const Matrix3d& Rp, double sg, double cg, double st, double ct,
                                        const Vector3d& q, const Vector3d& qd, Matrix3d& R, Matrix63d& SJ) {
  Matrix3d Bm;
  const bool mounted = !isIdentity(vb.mount);
  if (mounted) Bm.noalias() = Rp * vb.mount;
  const Matrix3d& B = mounted ? Bm : Rp;
  const Vector3d b0 = B.col(0), b1 = B.col(1), b2 = B.col(2);
  const Vector3d c0 = ct * b0 + st * b1;
  const Vector3d t1 = ct * b1 - st * b0;
  const Vector3d c1 = cg * t1 + sg * b2;
  const Vector3d c2 = cg * b2 - sg * t1;
  const Vector3d axis = c1 * sg + c2 * cg;  // R (0, sin γ, cos γ): the ϑ axis
  RelativeMotion m;
  m.w = c0 * qd[0] + axis * qd[2];
  m.dw = (qd[0] * qd[2]) * (c1 * cg - c2 * sg);
  m.rh = c1 * q[1];
  m.v = c1 * qd[1];
  R.col(0) = c0;
  R.col(1) = c1;
  R.col(2) = c2;
  const Vector3d zero = Vector3d::Zero();  // every half written once (SJ.setZero() became a `rep stos` in the portable build)
  SJ.col(0).head<3>() = vb.locked[0] ? zero : c0;
  SJ.col(0).tail<3>() = zero;
  SJ.col(1).head<3>() = zero;
  SJ.col(1).tail<3>() = vb.locked[1] ? zero : c1;
  SJ.col(2).head<3>() = vb.locked[2] ? zero : axis;
  SJ.col(2).tail<3>() = zero;
  return m;
}

// computeMotionSubspace's cartesian case: S_J = [0; R], locked columns zero.
inline void computeCartesianMotionSubspace(const VirtualBody& vb, const Matrix3d& R, Matrix63d& SJ) {
  SJ.topRows<3>().setZero();
  SJ.bottomRows<3>() = R;
  for (int c = 0; c < 3; ++c)
    if (vb.locked[c]) SJ.col(c).setZero();
}

// The kinematics of a model that is one cartesian root (R_p = I, ω_p = v_p = 0; Table 2's cartesian row: R_J = I,
// h = q, H^h = I): R = mount, ω = 0, r_h = R q, v = R q̇, p = r_a + r_h, c_J = 0, S_J = [0; R]. The numbers of the
// general loop below without its products by I and 0 (R, ω, S_J exactly; R q to round-off, as the compiler may
// contract it into multiply-adds differently there).
void computeCartesianRootKinematics(const VirtualBody& vb, KinematicsData& k, const State& state) {
  const Vector3d q = state.q.head<3>();
  Vector3d qd = state.qd.head<3>();
  for (int c = 0; c < 3; ++c)
    if (vb.locked[c]) qd[c] = 0.0;  // a locked column of H^h is zero: its rate plays no part
  k.cos_singular[0] = 1.0;
  Matrix3d& R = k.R[0];
  R = vb.mount;
  const bool attached = vb.attach.x() != 0.0 || vb.attach.y() != 0.0 || vb.attach.z() != 0.0;
  k.r_a[0] = attached ? vb.attach : Vector3d::Zero();
  k.r_h[0].noalias() = R * q;
  k.p[0] = k.r_a[0] + k.r_h[0];
  k.w[0].setZero();
  k.v[0].noalias() = R * qd;  // Eq. (3) with ω = 0
  k.c_J[0].setZero();
  Matrix63d& SJ = k.S_J[0];
  SJ.topRows<3>().setZero();
  SJ.bottomRows<3>() = R;
  for (int c = 0; c < 3; ++c)
    if (vb.locked[c]) SJ.col(c).setZero();
}

}  // namespace

void computeKinematics_BaseToTip(const Model& model, Data& data, const State& state) {
  auto& k = data.kin;
  const int n = model.numVirtualBodies();
  const Matrix3d identity = Matrix3d::Identity();
  const Vector3d zero = Vector3d::Zero();
  if (n == 1 && model.vbodies[0].type == VgcType::Cartesian) {  // one translating frame: no tree to walk
    computeCartesianRootKinematics(model.vbodies[0], k, state);
    return;
  }
  // The joints' sines and cosines first, a block of bodies at a time: they depend on q alone, so computed ahead of
  // the walk down the tree their latency chains (the series in findSinCos) overlap instead of holding up each joint.
  constexpr int kBlock = 16;
  JointSinCos jsc[kBlock];
  for (int i = 0; i < n; ++i) {
    if (i % kBlock == 0) {  // the block's angles gathered, their sines and cosines at once, then handed out
      double angle[3 * kBlock], sn[3 * kBlock], cs[3 * kBlock];
      int m = 0;
      const int end = std::min(n, i + kBlock);
      for (int j = i; j < end; ++j) {
        const double* q = state.q.data() + 3 * j;
        switch (model.vbodies[j].type) {
          case VgcType::Cable:
            angle[m++] = q[0];
            angle[m++] = q[2];
            break;
          case VgcType::Euler:
            for (int c = 0; c < 3; ++c) angle[m++] = q[c];
            break;
          case VgcType::Cartesian:
            break;
        }
      }
      findSinCosMany(angle, m, sn, cs);
      m = 0;
      for (int j = i; j < end; ++j) {
        JointSinCos& js = jsc[j - i];
        switch (model.vbodies[j].type) {
          case VgcType::Cable:
            js.sc[0] = {sn[m], cs[m]};
            js.sc[1] = {0.0, 1.0};
            js.sc[2] = {sn[m + 1], cs[m + 1]};
            m += 2;
            break;
          case VgcType::Euler:
            for (int c = 0; c < 3; ++c, ++m) js.sc[c] = {sn[m], cs[m]};
            break;
          case VgcType::Cartesian:
            for (int c = 0; c < 3; ++c) js.sc[c] = {0.0, 1.0};
            break;
        }
      }
    }
    const JointSinCos& sc = jsc[i % kBlock];
    const VirtualBody& vb = model.vbodies[i];
    const int par = vb.parent;
    const Vector3d q = state.q.segment<3>(3 * i);
    Vector3d qd = state.qd.segment<3>(3 * i);
    const bool root = par < 0;
    const Matrix3d& Rp = root ? identity : k.R[par];
    const Vector3d& pp = root ? zero : k.p[par];
    const Vector3d& vp = root ? zero : k.v[par];
    const Vector3d& wp = root ? zero : k.w[par];

    Matrix3d& R = k.R[i];
    RelativeMotion rel;
    if (vb.type == VgcType::Cable) {  // Table 2 written out: no JointTerms, R = R_p M Rz(ϑ) Rx(γ) by columns
      const auto [sg, cg] = sc.sc[0];
      const auto [st, ct] = sc.sc[2];
      k.cos_singular[i] = cg;
      for (int c = 0; c < 3; ++c)
        if (vb.locked[c]) qd[c] = 0.0;  // a locked column of H^Ω, H^h is zero: its rate plays no part
      rel = computeCableJoint(vb, Rp, sg, cg, st, ct, q, qd, R, k.S_J[i]);
    } else if (vb.type == VgcType::Cartesian) {  // R_J = I, h = q, H^h = I (Table 2): R = R_p M
      k.cos_singular[i] = 1.0;
      for (int c = 0; c < 3; ++c)
        if (vb.locked[c]) qd[c] = 0.0;
      if (isIdentity(vb.mount))
        R = Rp;
      else
        R.noalias() = Rp * vb.mount;
      rel.rh.noalias() = R * q;
      rel.v.noalias() = R * qd;
      computeCartesianMotionSubspace(vb, R, k.S_J[i]);
    } else {  // euler
      const JointTerms jt = computeJointTermsAndSingularCos(vb, q, qd, sc, k.cos_singular[i]);
      for (int c = 0; c < 3; ++c)
        if (vb.locked[c]) qd[c] = 0.0;  // a locked column of H^Ω, H^h is zero: its rate plays no part
      R.noalias() = Rp * jt.RJ;
      rel = findEulerRelativeMotion(R, jt, qd);
      computeEulerMotionSubspace(R, jt, k.S_J[i]);
    }
    const Vector3d& rh = rel.rh;
    const Vector3d w = wp + rel.w;  // Eq. (1)
    // Terms in r_a vanish for a joint at its parent's origin, and terms in h for an euler VGC (Table 2).
    const bool attached = vb.attach.x() != 0.0 || vb.attach.y() != 0.0 || vb.attach.z() != 0.0;
    const bool offset = vb.type != VgcType::Euler;
    Vector3d ra = zero;    // R_p a_i
    Vector3d v = vp;       // Eq. (3): v_p + ω_p × r_a + ω × r_h + R_i H^h q̇_i
    Vector3d cJ_v = zero;  // c_v at the joint point, below
    if (attached) {
      ra = Rp * vb.attach;
      v += wp.cross(ra);
      cJ_v += wp.cross(wp.cross(ra));
    }
    if (offset) {
      v += w.cross(rh) + rel.v;
      cJ_v += w.cross(w.cross(rh)) + 2.0 * w.cross(rel.v);
    }

    k.r_a[i] = ra;
    k.r_h[i] = rh;
    k.p[i] = pp + ra + rh;
    k.w[i] = w;
    k.v[i] = v;
    // KANE.md's σ, η recursions (Eqs. 2, 4) regrouped around c = (c_ω, c_v), the part due to the motion relative
    // to the parent, here at the joint point:
    //   c_ω = ω_p × (R H^Ω q̇) + R (dH^Ω/dt) q̇,
    //   c_v = ω_p × (ω_p × r_a) + ω × (ω × r_h) + 2 ω × (R H^h q̇).
    // The origin's c, σ, η and S follow in computeOriginKinematics.
    k.c_J[i].head<3>() = wp.cross(rel.w) + rel.dw;
    k.c_J[i].tail<3>() = cJ_v;
  }
}

void computeOriginKinematics(const Model& model, Data& data) {
  auto& k = data.kin;
  for (int i = 0; i < model.numVirtualBodies(); ++i) {
    const int par = model.vbodies[i].parent;
    const Vector3d& rh = k.r_h[i];
    // S = [1, 0; −S(r_h), 1] S_J (KANE.md, "The fast path"); a locked column stays zero.
    k.S[i].topRows<3>() = k.S_J[i].topRows<3>();
    for (int c = 0; c < 3; ++c) k.S[i].col(c).tail<3>() = k.S_J[i].col(c).tail<3>() + k.S_J[i].col(c).head<3>().cross(rh);
    // c at the origin: c_v + c_ω × r_h;  σ_i = σ_p + c_ω, η_i = η_p + σ_p × (r_a + r_h) + c_v (Eqs. 2, 4).
    const Vector3d c_w = k.c_J[i].head<3>();
    const Vector3d c_v = k.c_J[i].tail<3>() + c_w.cross(rh);
    k.c[i].head<3>() = c_w;
    k.c[i].tail<3>() = c_v;
    if (par < 0) {
      k.sigma[i] = c_w;
      k.eta[i] = c_v;
    } else {
      k.sigma[i] = k.sigma[par] + c_w;
      k.eta[i] = k.eta[par] + k.sigma[par].cross(k.r_a[i] + rh) + c_v;
    }
  }
}

void computePartials_BaseToTip(const Model& model, Data& data) {
  computeOriginKinematics(model, data);
  const auto& k = data.kin;
  auto& pd = data.partials;
  const int n = model.numVirtualBodies();
  for (int i = 0; i < n; ++i) {
    const int par = model.vbodies[i].parent;
    const Matrix3d Sr = skew(k.r_a[i] + k.r_h[i]);
    // β_i = β_p + R_i H^Ω E_i;  α_i = α_p − S(r_a) β_p − S(r_h) β_i + R_i H^h E_i (ancestor columns only)
    for (int j : model.ancestors[i]) {
      if (j == i) continue;
      pd.beta[i].middleCols<3>(3 * j) = pd.beta[par].middleCols<3>(3 * j);
      pd.alpha[i].middleCols<3>(3 * j) = pd.alpha[par].middleCols<3>(3 * j) - Sr * pd.beta[par].middleCols<3>(3 * j);
    }
    const Matrix3d RHO = k.S_J[i].topRows<3>();  // R_i H^Ω; R_i H^h is S_J's bottom rows
    pd.beta[i].middleCols<3>(3 * i) = RHO;
    pd.alpha[i].middleCols<3>(3 * i) = k.S_J[i].bottomRows<3>() - skew(k.r_h[i]) * RHO;
  }
}

PointKinematics findPointKinematics(const Data& data, int vbody, const Vector3d& c) {
  if (vbody < 0) return {Vector3d::Zero(), c, Vector3d::Zero()};
  const auto& k = data.kin;
  const Vector3d r = k.R[vbody] * c;
  return {r, k.p[vbody] + r, k.v[vbody] + k.w[vbody].cross(r)};
}

}  // namespace ppsim
