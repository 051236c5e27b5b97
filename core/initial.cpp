#include "core/initial.hpp"

#include <cmath>
#include <sstream>

#include "core/data.hpp"
#include "core/errors.hpp"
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

// The parent's frame and motion at virtual body i's joint (the parent's kinematics are already computed).
struct JointFrame {
  Matrix3d Rp = Matrix3d::Identity();                                            // parent → global
  Vector3d pp = Vector3d::Zero(), vp = Vector3d::Zero(), wp = Vector3d::Zero();  // parent origin, velocity, ω
  Vector3d ra = Vector3d::Zero();                                                // R_p a_i
  Matrix3d Rm = Matrix3d::Identity();                                            // R_p · mount
};

// A state for virtual body i: its (q_i, q̇_i).
struct JointState {
  Vector3d q = Vector3d::Zero(), qd = Vector3d::Zero();
};

std::string fmt(const Vector3d& v) {
  std::ostringstream os;
  os << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return os.str();
}

// The initial value `key` of the target's body cannot be taken by virtual body vb: `found` says why.
[[noreturn]] void failTarget(const Model& model, int body, int vb, const char* key, const std::string& found) {
  const VirtualBody& v = model.vbodies[vb];
  throw ModelError(ModelError::Part::Body, body, body >= 0 ? model.bodies[body].name : "", key,
                   "an initial state that virtual body \"" + v.name + "\" (" + vgcTypeName(v.type) + " VGC) can take", found);
}

// Least squares on the free columns of A; throws at `key` if the residual is not small.
Vector3d solveFree(const Model& model, const Matrix3d& A, const Vector3d& b, const Target& tg, int vb, const char* key,
                   const std::string& what) {
  const auto& locked = model.vbodies[vb].locked;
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
    failTarget(model, tg.body, vb, key,
               "the initial " + what + " cannot be reached by its virtual body's free coordinates (missing " + fmt(-res) + ")");
  return x;
}

Target targetFromBody(const Model& model, const InitialConditions& ic, int b) {
  const BodyInitial& bi = ic.bodies[b];
  Target t;
  t.body = b;
  t.s = model.bodies[b].com;
  t.p = bi.position;
  t.v = bi.velocity;
  t.has_attitude = bi.has_attitude;
  t.attitude = bi.attitude;
  t.w = bi.attitude * bi.body_rate;
  return t;
}

// What virtual body i must reach: the first body on it given a position, or, for a translating carrier
// (Fig. 3b) with no body of its own, its one rotating child's body. False if there is none.
bool findTarget(const Model& model, const InitialConditions& ic, int i, Target& tg) {
  for (int b : model.bodies_on[i])
    if (ic.bodies[b].given) {
      tg = targetFromBody(model, ic, b);
      return true;
    }
  if (model.vbodies[i].type != VgcType::Cartesian || !model.bodies_on[i].empty()) return false;
  int child = -1, nchild = 0;
  for (int j = i + 1; j < model.numVirtualBodies(); ++j)
    if (model.vbodies[j].parent == i) child = j, ++nchild;
  if (nchild != 1 || model.vbodies[child].type != VgcType::Euler) return false;
  for (int b : model.bodies_on[child])
    if (ic.bodies[b].given) {
      const Target ct = targetFromBody(model, ic, b);
      const Matrix3d Rc = ct.has_attitude ? ct.attitude : Matrix3d::Identity();
      const Vector3d rc = Rc * ct.s;
      tg.body = b;
      tg.s = model.vbodies[child].attach;
      tg.p = ct.p - rc;
      tg.v = ct.v - ct.w.cross(rc);
      return true;
    }
  return false;
}

JointFrame findJointFrame(const Model& model, const Data& data, int i) {
  const VirtualBody& vb = model.vbodies[i];
  JointFrame f;
  if (const int par = vb.parent; par >= 0) {
    f.Rp = data.kin.R[par];
    f.pp = data.kin.p[par];
    f.vp = data.kin.v[par];
    f.wp = data.kin.w[par];
  }
  f.ra = f.Rp * vb.attach;
  f.Rm = f.Rp * vb.mount;
  return f;
}

JointState solveCartesian(const Model& model, int i, const JointFrame& f, const Target& tg) {
  const VirtualBody& vb = model.vbodies[i];
  if (tg.has_attitude && (tg.attitude - f.Rm).norm() > 1e-9)
    failTarget(model, tg.body, i, "attitude_deg",
               "its attitude is fixed by a cartesian VGC (translation only); remove attitude_deg");
  JointState js;
  js.q = f.Rm.transpose() * (tg.p - f.pp - f.ra) - tg.s;
  const JointTerms jt = computeJointTerms(vb, js.q, js.qd);
  const Vector3d rs = f.Rm * (js.q + tg.s);
  js.qd = solveFree(model, f.Rm * jt.Hh, tg.v - f.vp - f.wp.cross(f.ra + rs), tg, i, "velocity", "velocity");
  return js;
}

JointState solveEuler(const Model& model, int i, const JointFrame& f, const Target& tg) {
  const VirtualBody& vb = model.vbodies[i];
  JointState js;
  js.q = eulerVgcFromRotation(f.Rm.transpose() * (tg.has_attitude ? tg.attitude : Matrix3d::Identity()));
  const JointTerms jt = computeJointTerms(vb, js.q, js.qd);
  const Matrix3d R = f.Rp * jt.RJ;  // jt.RJ already holds the mount
  const Vector3d pos = f.pp + f.ra + R * tg.s;
  if ((pos - tg.p).norm() > 1e-6 * (1.0 + tg.p.norm()))
    failTarget(
        model, tg.body, i, "position",
        "the initial position does not fit: an euler VGC only rotates, so the CoM must be at " + fmt(pos) + ", not " + fmt(tg.p));
  js.qd = solveFree(model, R * jt.HO, tg.w - f.wp, tg, i, "body_rate_deg", "angular velocity");
  const Vector3d vel = f.vp + f.wp.cross(f.ra) + tg.w.cross(R * tg.s);
  if ((vel - tg.v).norm() > 1e-6 * (1.0 + tg.v.norm()))
    failTarget(
        model, tg.body, i, "velocity",
        "the initial velocity does not fit: an euler VGC only rotates, so the CoM moves at " + fmt(vel) + ", not " + fmt(tg.v));
  return js;
}

JointState solveCable(const Model& model, const InitialConditions& ic, int i, const JointFrame& f, const Target& tg) {
  const VirtualBody& vb = model.vbodies[i];
  if (tg.body >= 0 && (ic.bodies[tg.body].has_attitude || ic.bodies[tg.body].has_rate))
    failTarget(model, tg.body, i, ic.bodies[tg.body].has_attitude ? "attitude_deg" : "body_rate_deg",
               "rides on a cable VGC: its attitude and rate follow from the line; remove attitude_deg and body_rate_deg");
  // Solve Rz(ϑ)Rx(γ)(s_x, d + s_y, s_z) = w for (γ, d, ϑ), w in the joint frame.
  const Vector3d w = f.Rm.transpose() * (tg.p - f.pp - f.ra);
  const Vector3d& s = tg.s;
  const double lat2 = s.x() * s.x() + s.z() * s.z();
  if (w.squaredNorm() <= lat2 + 1e-12)
    failTarget(model, tg.body, i, "position", "the initial position is on top of its attachment point: a cable VGC needs d > 0");
  const double d = std::sqrt(w.squaredNorm() - lat2) - s.y();
  const double b = d + s.y();
  const double rho = std::sqrt(b * b + s.z() * s.z());
  const double delta = std::atan2(s.z(), b);
  const double gamma = std::asin(std::clamp(w.z() / rho, -1.0, 1.0)) - delta;
  const double yp = std::cos(gamma) * b - std::sin(gamma) * s.z();
  const double theta = std::atan2(w.y(), w.x()) - std::atan2(yp, s.x());
  JointState js;
  js.q = Vector3d(gamma, d, std::remainder(theta, 2.0 * M_PI));
  if (d <= 0.0) failTarget(model, tg.body, i, "position", "the initial position gives a cable length d <= 0");
  const JointTerms jt = computeJointTerms(vb, js.q, js.qd);
  const Matrix3d R = f.Rp * jt.RJ;  // jt.RJ already holds the mount
  const Vector3d hs = jt.h + s;
  js.qd =
      solveFree(model, R * (jt.Hh - skew(hs) * jt.HO), tg.v - f.vp - f.wp.cross(f.ra + R * hs), tg, i, "velocity", "velocity");
  return js;
}

// Every body given an initial state must now have it, including bodies sharing a virtual body.
void checkBodiesReached(const Model& model, Data& data, const State& st, const InitialConditions& ic) {
  computeKinematics_BaseToTip(model, data, st);
  for (int b = 0; b < static_cast<int>(model.bodies.size()); ++b) {
    if (!ic.bodies[b].given) continue;
    const RealBody& rb = model.bodies[b];
    const PointKinematics pk = findPointKinematics(data, rb.vbody, rb.com);
    const BodyInitial& bi = ic.bodies[b];
    const bool position_off = (pk.p - bi.position).norm() > 1e-6 * (1.0 + bi.position.norm());
    if (position_off || (pk.v - bi.velocity).norm() > 1e-6 * (1.0 + bi.velocity.norm()))
      failTarget(model, b, rb.vbody, position_off ? "position" : "velocity",
                 "its initial position/velocity conflict with the virtual-body tree: it is at " + fmt(pk.p) + " moving at " +
                     fmt(pk.v) + "; give the initial state to one body per virtual body");
    if (bi.has_attitude && (data.kin.R[rb.vbody] - bi.attitude).norm() > 1e-6)
      failTarget(model, b, rb.vbody, "attitude_deg", "its initial attitude conflicts with the virtual-body tree");
  }
}

}  // namespace

State makeInitialState(const Model& model, const InitialConditions& ic) {
  State st(model);
  Data data(model);
  for (int i = 0; i < model.numVirtualBodies(); ++i) {
    const VirtualBody& vb = model.vbodies[i];
    if (ic.vbodies[i].given) {
      st.q.segment<3>(3 * i) = ic.vbodies[i].q;
      st.qd.segment<3>(3 * i) = ic.vbodies[i].qd;
      for (int c = 0; c < 3; ++c)
        if (vb.locked[c]) st.qd[3 * i + c] = 0.0;
      continue;
    }
    Target tg;
    if (!findTarget(model, ic, i, tg))
      throw ModelError(ModelError::Part::VirtualBody, i, vb.name, "",
                       "an initial state for virtual body \"" + vb.name + "\": q, or a position for a [[body]] riding on it",
                       "neither");
    computeKinematics_BaseToTip(model, data, st);
    const JointFrame f = findJointFrame(model, data, i);
    JointState js;
    switch (vb.type) {
      case VgcType::Cartesian:
        js = solveCartesian(model, i, f, tg);
        break;
      case VgcType::Euler:
        js = solveEuler(model, i, f, tg);
        break;
      case VgcType::Cable:
        js = solveCable(model, ic, i, f, tg);
        break;
    }
    st.q.segment<3>(3 * i) = js.q;
    st.qd.segment<3>(3 * i) = js.qd;
  }
  checkBodiesReached(model, data, st, ic);
  return st;
}

}  // namespace ppsim
