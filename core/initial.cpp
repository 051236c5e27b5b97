#include "core/initial.hpp"

#include <cmath>
#include <sstream>

#include "core/data.hpp"
#include "core/kinematics.hpp"

namespace ppsim {

namespace {

struct Target {
  int body = -1;                  // real body that gave it (-1: derived from a child)
  Vector3d s = Vector3d::Zero();  // the targeted point, offset from the VGC's h (child frame) [m]
  Vector3d p, v;                  // its wanted global position and velocity
  bool has_attitude = false;
  Matrix3d attitude = Matrix3d::Identity();
  Vector3d w = Vector3d::Zero();  // wanted angular velocity, global
};

std::string fmt(const Vector3d& v) {
  std::ostringstream os;
  os << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return os.str();
}

// Least squares on the free columns of A; throws if the residual is not small.
Vector3d solveFree(const Matrix3d& A, const Vector3d& b, const std::array<bool, 3>& locked, const Target& tg, int vb,
                   const std::string& what) {
  int nf = 0;
  Eigen::Matrix<double, 3, Eigen::Dynamic> Af(3, 3);
  std::array<int, 3> cols{};
  for (int c = 0; c < 3; ++c)
    if (!locked[c]) {
      Af.col(nf) = A.col(c);
      cols[nf++] = c;
    }
  Vector3d x = Vector3d::Zero();
  if (nf > 0) {
    const Eigen::MatrixXd Am = Af.leftCols(nf);
    const Eigen::VectorXd xf = Am.colPivHouseholderQr().solve(b);
    for (int k = 0; k < nf; ++k) x[cols[k]] = xf[k];
  }
  const Vector3d res = A * x - b;
  if (!x.allFinite() || res.norm() > 1e-6 * (1.0 + b.norm()))
    throw InitialStateError(
        tg.body, vb,
        "the initial " + what + " cannot be reached by its virtual body's free coordinates (missing " + fmt(-res) + ")");
  return x;
}

}  // namespace

State makeInitialState(const Model& model, const InitialConditions& ic) {
  const int n = model.numVirtualBodies();
  State st(model);
  Data data(model);
  auto targetFromBody = [&](int b) {
    const BodyInitial& bi = ic.bodies[b];
    const RealBody& rb = model.bodies[b];
    Target t;
    t.body = b;
    t.s = rb.com;
    t.p = bi.position;
    t.v = bi.velocity;
    t.has_attitude = bi.has_attitude;
    t.attitude = bi.attitude;
    t.w = bi.attitude * bi.body_rate;
    return t;
  };
  for (int i = 0; i < n; ++i) {
    const VirtualBody& vb = model.vbodies[i];
    if (ic.vbodies[i].given) {
      st.q.segment<3>(3 * i) = ic.vbodies[i].q;
      st.qd.segment<3>(3 * i) = ic.vbodies[i].qd;
      for (int c = 0; c < 3; ++c)
        if (vb.locked[c]) st.qd[3 * i + c] = 0.0;
      continue;
    }
    Target tg;
    bool found = false;
    for (int b : model.bodies_on[i])
      if (ic.bodies[b].given) {
        tg = targetFromBody(b);
        found = true;
        break;
      }
    if (!found && vb.type == VgcType::Cartesian && model.bodies_on[i].empty()) {
      // A translating carrier (Fig. 3b): take the target from its one rotating child.
      int child = -1, nchild = 0;
      for (int j = i + 1; j < n; ++j)
        if (model.vbodies[j].parent == i) child = j, ++nchild;
      if (nchild == 1 && model.vbodies[child].type == VgcType::Euler) {
        for (int b : model.bodies_on[child])
          if (ic.bodies[b].given) {
            const Target ct = targetFromBody(b);
            const Matrix3d Rc = ct.has_attitude ? ct.attitude : Matrix3d::Identity();
            const Vector3d rc = Rc * ct.s;
            tg.body = b;
            tg.s = model.vbodies[child].attach;
            tg.p = ct.p - rc;
            tg.v = ct.v - ct.w.cross(rc);
            found = true;
            break;
          }
      }
    }
    if (!found) throw InitialStateError(-1, i, "has no initial state: give an initial position to a body on it, or `q` for it");

    computeKinematics_BaseToTip(model, data, st);
    const int par = vb.parent;
    const Matrix3d Rp = par >= 0 ? data.kin.R[par] : Matrix3d::Identity();
    const Vector3d pp = par >= 0 ? data.kin.p[par] : Vector3d::Zero();
    const Vector3d vp = par >= 0 ? data.kin.v[par] : Vector3d::Zero();
    const Vector3d wp = par >= 0 ? data.kin.w[par] : Vector3d::Zero();
    const Vector3d ra = Rp * vb.attach;
    const Matrix3d Rm = Rp * vb.mount;
    Vector3d q = Vector3d::Zero(), qd = Vector3d::Zero();

    switch (vb.type) {
      case VgcType::Cartesian: {
        if (tg.has_attitude && (tg.attitude - Rm).norm() > 1e-9)
          throw InitialStateError(tg.body, i, "its attitude is fixed by a cartesian VGC (translation only); remove attitude_deg");
        q = Rm.transpose() * (tg.p - pp - ra) - tg.s;
        const JointTerms jt = computeJointTerms(vb, q, qd);
        const Vector3d rs = Rm * (q + tg.s);
        qd = solveFree(Rm * jt.Hh, tg.v - vp - wp.cross(ra + rs), vb.locked, tg, i, "velocity");
        break;
      }
      case VgcType::Euler: {
        const Matrix3d Rw = tg.has_attitude ? tg.attitude : Matrix3d::Identity();
        q = eulerVgcFromRotation(Rm.transpose() * Rw);
        const JointTerms jt = computeJointTerms(vb, q, qd);
        const Matrix3d R = Rp * jt.RJ;  // jt.RJ already holds the mount
        const Vector3d pos = pp + ra + R * tg.s;
        if ((pos - tg.p).norm() > 1e-6 * (1.0 + tg.p.norm()))
          throw InitialStateError(tg.body, i,
                                  "the initial position does not fit: an euler VGC only rotates, so the CoM must be at " +
                                      fmt(pos) + ", not " + fmt(tg.p));
        qd = solveFree(R * jt.HO, tg.w - wp, vb.locked, tg, i, "angular velocity");
        const Vector3d vel = vp + wp.cross(ra) + tg.w.cross(R * tg.s);
        if ((vel - tg.v).norm() > 1e-6 * (1.0 + tg.v.norm()))
          throw InitialStateError(tg.body, i,
                                  "the initial velocity does not fit: an euler VGC only rotates, so the CoM moves at " +
                                      fmt(vel) + ", not " + fmt(tg.v));
        break;
      }
      case VgcType::Cable: {
        if (tg.body >= 0 && (ic.bodies[tg.body].has_attitude || ic.bodies[tg.body].has_rate))
          throw InitialStateError(
              tg.body, i,
              "rides on a cable VGC: its attitude and rate follow from the line; remove attitude_deg and body_rate_deg");
        // Solve Rz(ϑ)Rx(γ)(s_x, d + s_y, s_z) = w for (γ, d, ϑ), w in the joint frame.
        const Vector3d w = Rm.transpose() * (tg.p - pp - ra);
        const Vector3d& s = tg.s;
        const double lat2 = s.x() * s.x() + s.z() * s.z();
        if (w.squaredNorm() <= lat2 + 1e-12)
          throw InitialStateError(tg.body, i, "the initial position is on top of its attachment point: a cable VGC needs d > 0");
        const double d = std::sqrt(w.squaredNorm() - lat2) - s.y();
        const double b = d + s.y();
        const double rho = std::sqrt(b * b + s.z() * s.z());
        const double delta = std::atan2(s.z(), b);
        const double gamma = std::asin(std::clamp(w.z() / rho, -1.0, 1.0)) - delta;
        const double yp = std::cos(gamma) * b - std::sin(gamma) * s.z();
        const double theta = std::atan2(w.y(), w.x()) - std::atan2(yp, s.x());
        q = Vector3d(gamma, d, std::remainder(theta, 2.0 * M_PI));
        if (d <= 0.0) throw InitialStateError(tg.body, i, "the initial position gives a cable length d <= 0");
        const JointTerms jt = computeJointTerms(vb, q, qd);
        const Matrix3d R = Rp * jt.RJ;  // jt.RJ already holds the mount
        const Vector3d hs = jt.h + s;
        qd = solveFree(R * (jt.Hh - skew(hs) * jt.HO), tg.v - vp - wp.cross(ra + R * hs), vb.locked, tg, i, "velocity");
        break;
      }
    }
    st.q.segment<3>(3 * i) = q;
    st.qd.segment<3>(3 * i) = qd;
  }
  // Every body given an initial state must now have it, including bodies sharing a virtual body.
  computeKinematics_BaseToTip(model, data, st);
  for (int b = 0; b < static_cast<int>(model.bodies.size()); ++b) {
    if (!ic.bodies[b].given) continue;
    const RealBody& rb = model.bodies[b];
    const PointKinematics pk = findPointKinematics(data, rb.vbody, rb.com);
    const BodyInitial& bi = ic.bodies[b];
    if ((pk.p - bi.position).norm() > 1e-6 * (1.0 + bi.position.norm()) ||
        (pk.v - bi.velocity).norm() > 1e-6 * (1.0 + bi.velocity.norm()))
      throw InitialStateError(b, rb.vbody,
                              "its initial position/velocity conflict with the virtual-body tree: it is at " + fmt(pk.p) +
                                  " moving at " + fmt(pk.v) + "; give the initial state to one body per virtual body");
    if (bi.has_attitude && (data.kin.R[rb.vbody] - bi.attitude).norm() > 1e-6)
      throw InitialStateError(b, rb.vbody, "its initial attitude conflicts with the virtual-body tree");
  }
  return st;
}

}  // namespace ppsim
