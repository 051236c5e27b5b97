#include "core/kinematics.hpp"

#include <cmath>

namespace ppsim {

namespace {

struct SinCos {
  double s, c;
};

// sin and cos of one angle [rad], as std::sin and std::cos to within an ulp or two: glibc's sincos saves and
// restores the floating-point environment on every call, and a joint costs two or three of them. Cody-Waite
// reduction a = k π/2 + r with |r| ≤ π/4, then the Taylor series of sin r and cos r (the first omitted terms,
// r¹⁷/17! and r¹⁸/18!, are below 5e-17). Large |a| and NaN go to std::sin and std::cos.
inline SinCos findSinCos(double a) {
  if (!(std::abs(a) < 1e5)) return {std::sin(a), std::cos(a)};
  constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;
  constexpr double kPio2Hi = 0x1.921fb544p+0;        // π/2 to 33 bits, so that k · kPio2Hi is exact
  constexpr double kPio2Lo = 0x1.0b4611a626331p-34;  // π/2 − kPio2Hi
  constexpr double kRound = 0x1.8p52;                // adding and subtracting it rounds to an integer
  const double k = (a * kTwoOverPi + kRound) - kRound;
  const double r = (a - k * kPio2Hi) - k * kPio2Lo;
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
  switch (static_cast<long long>(k) & 3) {  // the quadrant: sin, cos of a = k π/2 + r
    case 0:
      return {s, c};
    case 1:
      return {c, -s};
    case 2:
      return {-s, -c};
    default:
      return {-c, s};
  }
}

// Exact test: a mount left at its default costs no 3 × 3 product.
inline bool isIdentity(const Matrix3d& m) { return (m.array() == Matrix3d::Identity().array()).all(); }

// Table 2 for one virtual body; also the cosine that vanishes at its coordinate singularity.
inline JointTerms computeJointTermsAndSingularCos(const VirtualBody& vb, const Vector3d& q, const Vector3d& qd,
                                                  double& cos_singular) {
  JointTerms j;
  cos_singular = 1.0;
  switch (vb.type) {
    case VgcType::Cable: {  // q = (γ, d, ϑ), R_J = Rz(ϑ)Rx(γ), h = (0, d, 0)
      const auto [sg, cg] = findSinCos(q[0]);
      const auto [st, ct] = findSinCos(q[2]);
      j.RJ << ct, -st * cg, st * sg, st, ct * cg, -ct * sg, 0, sg, cg;
      j.h = Vector3d(0.0, q[1], 0.0);
      j.HO << 1, 0, 0, 0, 0, sg, 0, 0, cg;
      j.Hh << 0, 0, 0, 0, 1, 0, 0, 0, 0;
      j.dHO << 0, 0, 0, 0, 0, cg * qd[0], 0, 0, -sg * qd[0];
      cos_singular = cg;
      break;
    }
    case VgcType::Euler: {  // q = (γ, φ, ϑ), R_J = Ry(φ)Rz(ϑ)Rx(γ), h = 0
      const auto [sg, cg] = findSinCos(q[0]);
      const auto [sp, cp] = findSinCos(q[1]);
      const auto [st, ct] = findSinCos(q[2]);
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
  return computeJointTermsAndSingularCos(vb, q, qd, cos_singular);
}

void computeKinematics_BaseToTip(const Model& model, Data& data, const State& state) {
  auto& k = data.kin;
  const int n = model.numVirtualBodies();
  const Matrix3d identity = Matrix3d::Identity();
  const Vector3d zero = Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const VirtualBody& vb = model.vbodies[i];
    const int par = vb.parent;
    const Vector3d q = state.q.segment<3>(3 * i);
    Vector3d qd = state.qd.segment<3>(3 * i);
    const JointTerms jt = computeJointTermsAndSingularCos(vb, q, qd, k.cos_singular[i]);
    for (int c = 0; c < 3; ++c)
      if (vb.locked[c]) qd[c] = 0.0;  // a locked column of H^Ω, H^h is zero: its rate plays no part

    const bool root = par < 0;
    const Matrix3d& Rp = root ? identity : k.R[par];
    const Vector3d& pp = root ? zero : k.p[par];
    const Vector3d& vp = root ? zero : k.v[par];
    const Vector3d& wp = root ? zero : k.w[par];
    const Vector3d& sp = root ? zero : k.sigma[par];
    const Vector3d& ep = root ? zero : k.eta[par];

    Matrix3d& R = k.R[i];
    R.noalias() = Rp * jt.RJ;
    // R H^Ω q̇, R (dH^Ω/dt) q̇, R h and R H^h q̇ from the sparsity of Table 2 (no 3 × 3 products).
    Vector3d wrel = zero, dwrel = zero, rh = zero, vrel = zero;
    switch (vb.type) {
      case VgcType::Cable: {  // H^Ω q̇ = (γ̇, sin γ ϑ̇, cos γ ϑ̇), (dH^Ω/dt) q̇ = γ̇ ϑ̇ (0, cos γ, −sin γ), h = d e_y
        const double sg = jt.HO(1, 2), cg = jt.HO(2, 2);
        wrel = R.col(0) * qd[0] + (R.col(1) * sg + R.col(2) * cg) * qd[2];
        dwrel = (qd[0] * qd[2]) * (R.col(1) * cg - R.col(2) * sg);
        rh = R.col(1) * q[1];
        vrel = R.col(1) * qd[1];
        break;
      }
      case VgcType::Euler:  // h = 0
        wrel.noalias() = R * (jt.HO * qd);
        dwrel.noalias() = R * (jt.dHO * qd);
        break;
      case VgcType::Cartesian:  // H^Ω = 0, h = q, H^h = I
        rh.noalias() = R * q;
        vrel.noalias() = R * qd;
        break;
    }
    const Vector3d w = wp + wrel;  // Eq. (1)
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
      v += w.cross(rh) + vrel;
      cJ_v += w.cross(w.cross(rh)) + 2.0 * w.cross(vrel);
    }

    k.r_a[i] = ra;
    k.r_h[i] = rh;
    k.HO[i] = jt.HO;
    k.Hh[i] = jt.Hh;
    k.p[i] = pp + ra + rh;
    k.w[i] = w;
    k.v[i] = v;
    // Eqs. (2), (4), KANE.md's σ, η recursions regrouped around c = (c_ω, c_v), the part due to the motion
    // relative to the parent: σ_i = σ_p + c_ω, η_i = η_p + σ_p × (r_a + r_h) + c_v, where
    //   c_ω = ω_p × (R H^Ω q̇) + R (dH^Ω/dt) q̇,
    //   c_v = ω_p × (ω_p × r_a) + ω × (ω × r_h) + 2 ω × (R H^h q̇)   at the joint point (c_J),
    //   c_v + c_ω × r_h                                             at the origin (c).
    const Vector3d c_w = wp.cross(wrel) + dwrel;
    const Vector3d c_v = offset ? Vector3d(cJ_v + c_w.cross(rh)) : cJ_v;
    k.sigma[i] = sp + c_w;
    k.eta[i] = ep + sp.cross(ra + rh) + c_v;
    k.c[i].head<3>() = c_w;
    k.c[i].tail<3>() = c_v;
    k.c_J[i].head<3>() = c_w;
    k.c_J[i].tail<3>() = cJ_v;
    // Motion subspace at the joint point, S_J = [R H^Ω; R H^h], and at the origin, S = [1, 0; −S(r_h), 1] S_J,
    // column by column from the sparsity of Table 2; a locked column is zero in H^Ω and H^h, hence in S and S_J.
    Matrix63d& SJ = k.S_J[i];
    Matrix63d& S = k.S[i];
    switch (vb.type) {
      case VgcType::Cable: {  // H^Ω = [e_x, 0, sin γ e_y + cos γ e_z], H^h = [0, e_y, 0]
        const Vector3d w2 = R.col(1) * jt.HO(1, 2) + R.col(2) * jt.HO(2, 2);
        SJ.setZero();
        SJ.col(0).head<3>() = R.col(0);
        SJ.col(1).tail<3>() = R.col(1);
        SJ.col(2).head<3>() = w2;
        S.col(0).head<3>() = R.col(0);
        S.col(0).tail<3>() = R.col(0).cross(rh);
        S.col(1) = SJ.col(1);
        S.col(2).head<3>() = w2;
        S.col(2).tail<3>() = w2.cross(rh);
        break;
      }
      case VgcType::Euler:  // h = 0: S = S_J
        SJ.topRows<3>().noalias() = R * jt.HO;
        SJ.bottomRows<3>().setZero();
        S = SJ;
        break;
      case VgcType::Cartesian:  // H^Ω = 0, H^h = I: S = S_J
        SJ.topRows<3>().setZero();
        SJ.bottomRows<3>() = R;
        S = SJ;
        break;
    }
    for (int c = 0; c < 3; ++c)
      if (vb.locked[c]) {
        SJ.col(c).setZero();
        S.col(c).setZero();
      }
  }
}

void computePartials_BaseToTip(const Model& model, Data& data) {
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
    const Matrix3d RHO = k.R[i] * k.HO[i];
    pd.beta[i].middleCols<3>(3 * i) = RHO;
    pd.alpha[i].middleCols<3>(3 * i) = k.R[i] * k.Hh[i] - skew(k.r_h[i]) * RHO;
  }
}

PointKinematics findPointKinematics(const Data& data, int vbody, const Vector3d& c) {
  if (vbody < 0) return {Vector3d::Zero(), c, Vector3d::Zero()};
  const auto& k = data.kin;
  const Vector3d r = k.R[vbody] * c;
  return {r, k.p[vbody] + r, k.v[vbody] + k.w[vbody].cross(r)};
}

}  // namespace ppsim
