// Reference Newton–Euler simulator; see newton_euler.hpp for conventions.
#include "newton_euler.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ppsim::ref {

namespace {

Eigen::Quaterniond toQuat(const Eigen::Vector4d& c) {
  return Eigen::Quaterniond(c[3], c[0], c[1], c[2]);  // (w, x, y, z)
}

// Rotation matrix body -> global of a (possibly slightly unnormalised) quaternion.
Eigen::Matrix3d rotation(const Eigen::Vector4d& c) { return toQuat(c).normalized().toRotationMatrix(); }

}  // namespace

int System::addBody(const Body& body) {
  Body b = body;
  if (!b.fixed && !(b.mass > 0.0)) {
    throw std::invalid_argument("ppsim::ref::System::addBody: mass must be > 0");
  }
  if (b.attitude.norm() == 0.0) {
    throw std::invalid_argument("ppsim::ref::System::addBody: zero quaternion");
  }
  b.attitude.normalize();
  Eigen::Matrix3d inv = Eigen::Matrix3d::Zero();
  if (!b.added_mass.isZero(0.0) && (b.isPointMass() || b.fixed)) {
    throw std::invalid_argument("ppsim::ref::System::addBody: added mass needs a free rigid body");
  }
  if (!b.isPointMass()) {
    const Eigen::Matrix3d& J = b.inertia;
    Eigen::LLT<Eigen::Matrix3d> llt(J);
    if (!J.isApprox(J.transpose(), 1e-12) || llt.info() != Eigen::Success) {
      throw std::invalid_argument("ppsim::ref::System::addBody: inertia must be zero or symmetric positive definite");
    }
    inv = llt.solve(Eigen::Matrix3d::Identity());
  }
  bodies_.push_back(b);
  inv_inertia_.push_back(inv);
  return static_cast<int>(bodies_.size()) - 1;
}

int System::addLine(const Line& line) {
  for (const LineEnd* e : {&line.a, &line.b}) {
    if (e->body != kGround && (e->body < 0 || e->body >= bodyCount())) {
      throw std::out_of_range("ppsim::ref::System::addLine: bad body index " + std::to_string(e->body));
    }
  }
  if (line.stiffness < 0.0 || line.damping < 0.0 || line.free_length < 0.0) {
    throw std::invalid_argument("ppsim::ref::System::addLine: k, c, L0 must be >= 0");
  }
  lines_.push_back(line);
  return static_cast<int>(lines_.size()) - 1;
}

const Body& System::body(int i) const {
  if (i < 0 || i >= bodyCount()) throw std::out_of_range("ppsim::ref::System::body");
  return bodies_[static_cast<std::size_t>(i)];
}

const Line& System::line(int i) const {
  if (i < 0 || i >= lineCount()) throw std::out_of_range("ppsim::ref::System::line");
  return lines_[static_cast<std::size_t>(i)];
}

void System::loadState(std::vector<State>& s) const {
  s.resize(bodies_.size());
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    const Body& b = bodies_[i];
    s[i].p = b.position;
    s[i].v = b.velocity;
    s[i].q = b.attitude.coeffs();
    s[i].w = b.omega;
  }
}

System::LineEval System::evalLine(const Line& line, const std::vector<State>& s, const std::vector<Eigen::Matrix3d>& R) const {
  LineEval e;
  Eigen::Vector3d pA, pB, vA, vB;
  auto endpoint = [&](const LineEnd& end, Eigen::Vector3d& pos, Eigen::Vector3d& vel, Eigen::Vector3d& lever) {
    if (end.body == kGround) {
      pos = end.point;
      vel.setZero();
      lever.setZero();
      return;
    }
    const std::size_t i = static_cast<std::size_t>(end.body);
    const State& st = s[i];
    lever = R[i] * end.point;
    pos = st.p + lever;
    if (bodies_[i].fixed) {
      vel.setZero();
    } else {
      vel = st.v + (R[i] * st.w).cross(lever);  // v + w x r (global)
    }
  };
  endpoint(line.a, pA, vA, e.rA);
  endpoint(line.b, pB, vB, e.rB);

  const Eigen::Vector3d d = pB - pA;
  e.length = d.norm();
  e.u = e.length > 0.0 ? Eigen::Vector3d(d / e.length) : Eigen::Vector3d::Zero();
  e.length_rate = e.u.dot(vB - vA);

  const double stretch = e.length - line.free_length;
  double f = line.stiffness * stretch + line.damping * e.length_rate;
  if (line.tension_only) f = stretch <= 0.0 ? 0.0 : std::max(f, 0.0);
  e.force = f;
  return e;
}

System::LineEval System::evalLine(const Line& line, const std::vector<State>& s) const {
  std::vector<Eigen::Matrix3d> R;
  rotations(s, R);
  return evalLine(line, s, R);
}

void System::rotations(const std::vector<State>& s, std::vector<Eigen::Matrix3d>& R) {
  R.resize(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) R[i] = rotation(s[i].q);
}

void System::derivative(const std::vector<State>& s, std::vector<State>& ds) {
  const std::size_t n = bodies_.size();
  rotations(s, rot_);  // once per body: every line end and the torque below use it
  for (std::size_t i = 0; i < n; ++i) {
    force_[i] = bodies_[i].mass * gravity_ + bodies_[i].external_force;
    torque_[i] = bodies_[i].external_torque;
  }
  for (const Line& line : lines_) {
    const LineEval e = evalLine(line, s, rot_);
    const Eigen::Vector3d F = e.force * e.u;  // acts +F at A, -F at B
    if (line.a.body != kGround) {
      const std::size_t a = static_cast<std::size_t>(line.a.body);
      force_[a] += F;
      torque_[a] += e.rA.cross(F);
    }
    if (line.b.body != kGround) {
      const std::size_t b = static_cast<std::size_t>(line.b.body);
      force_[b] -= F;
      torque_[b] -= e.rB.cross(F);
    }
  }

  for (std::size_t i = 0; i < n; ++i) {
    const Body& b = bodies_[i];
    State& d = ds[i];
    if (b.fixed) {
      d.p.setZero();
      d.v.setZero();
      d.q.setZero();
      d.w.setZero();
      continue;
    }
    d.p = s[i].v;
    if (!b.added_mass.isZero(0.0)) {
      addedMassDerivative(b, s[i], rot_[i], force_[i], torque_[i], d);
      continue;
    }
    d.v = force_[i] / b.mass;
    if (b.isPointMass()) {
      d.q.setZero();
      d.w.setZero();
      continue;
    }
    // Newton–Euler equations (Euler's rigid-body equations) in body axes.
    const Eigen::Vector3d& w = s[i].w;
    const Eigen::Vector3d M_B = rot_[i].transpose() * torque_[i];
    d.w = inv_inertia_[i] * (M_B - w.cross(b.inertia * w));
    // dq/dt = 0.5 q ⊗ (0, w_B)
    const Eigen::Quaterniond qd = toQuat(s[i].q) * Eigen::Quaterniond(0.0, w.x(), w.y(), w.z());
    d.q = 0.5 * qd.coeffs();
  }
}

void System::addedMassDerivative(const Body& b, const State& s, const Eigen::Matrix3d& R, const Eigen::Vector3d& force,
                                 const Eigen::Vector3d& torque, State& d) const {
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  auto S = [](const Eigen::Vector3d& x) {
    Eigen::Matrix3d m;
    m << 0.0, -x.z(), x.y(), x.z(), 0.0, -x.x(), -x.y(), x.x(), 0.0;
    return m;
  };
  const Eigen::Vector3d& w = s.w;
  const Eigen::Vector3d vB = R.transpose() * s.v;
  Vector6d nu;
  nu << vB, w;
  Vector6d nu_c = Vector6d::Zero(), dnu_c = Vector6d::Zero();
  if (wind_) {
    const Eigen::Vector3d wc = R.transpose() * wind_(s.p, stage_time_);
    nu_c.head<3>() = wc;
    dnu_c.head<3>() = R.transpose() * wind_rate_(s.p, s.v, stage_time_) - w.cross(wc);
  }
  const Vector6d nu_r = nu - nu_c;
  const Matrix6d& MA = b.added_mass;
  Matrix6d MRB = Matrix6d::Zero();
  MRB.topLeftCorner<3, 3>() = b.mass * Eigen::Matrix3d::Identity();
  MRB.bottomRightCorner<3, 3>() = b.inertia;
  Vector6d CRB;  // C_RB(nu) nu, CoM origin
  CRB << b.mass * w.cross(vB), w.cross(b.inertia * w);
  const Eigen::Vector3d a1 = MA.topRows<3>() * nu_r, a2 = MA.bottomRows<3>() * nu_r;  // A11 nu1 + A12 nu2, A21 nu1 + A22 nu2
  Matrix6d CA = Matrix6d::Zero();
  CA.topRightCorner<3, 3>() = -S(a1);
  CA.bottomLeftCorner<3, 3>() = -S(a1);
  CA.bottomRightCorner<3, 3>() = -S(a2);
  Vector6d tau;
  tau << R.transpose() * force, R.transpose() * torque;
  const Vector6d dnu = (MRB + MA).ldlt().solve(tau - CRB - CA * nu_r + MA * dnu_c);
  d.v = R * (dnu.head<3>() + w.cross(vB));  // d/dt (R v_B) = R (dv_B/dt + w_B x v_B)
  d.w = dnu.tail<3>();
  const Eigen::Quaterniond qd = toQuat(s.q) * Eigen::Quaterniond(0.0, w.x(), w.y(), w.z());
  d.q = 0.5 * qd.coeffs();
}

void System::ensureScratch() {
  const std::size_t n = bodies_.size();
  for (auto* v : {&y0_, &ytmp_, &k1_, &k2_, &k3_, &k4_}) v->resize(n);
  force_.resize(n);
  torque_.resize(n);
}

void System::step(double h) {
  ensureScratch();
  const std::size_t n = bodies_.size();
  loadState(y0_);

  auto stage = [&](const std::vector<State>& k, double a) {
    for (std::size_t i = 0; i < n; ++i) {
      ytmp_[i].p = y0_[i].p + a * k[i].p;
      ytmp_[i].v = y0_[i].v + a * k[i].v;
      ytmp_[i].q = y0_[i].q + a * k[i].q;
      ytmp_[i].w = y0_[i].w + a * k[i].w;
    }
  };

  stage_time_ = time_;
  derivative(y0_, k1_);
  stage(k1_, 0.5 * h);
  stage_time_ = time_ + 0.5 * h;
  derivative(ytmp_, k2_);
  stage(k2_, 0.5 * h);
  derivative(ytmp_, k3_);
  stage(k3_, h);
  stage_time_ = time_ + h;
  derivative(ytmp_, k4_);

  const double c = h / 6.0;
  for (std::size_t i = 0; i < n; ++i) {
    Body& b = bodies_[i];
    if (b.fixed) continue;
    b.position = y0_[i].p + c * (k1_[i].p + 2.0 * k2_[i].p + 2.0 * k3_[i].p + k4_[i].p);
    b.velocity = y0_[i].v + c * (k1_[i].v + 2.0 * k2_[i].v + 2.0 * k3_[i].v + k4_[i].v);
    if (b.isPointMass()) continue;
    const Eigen::Vector4d q = y0_[i].q + c * (k1_[i].q + 2.0 * k2_[i].q + 2.0 * k3_[i].q + k4_[i].q);
    b.attitude = toQuat(q).normalized();
    b.omega = y0_[i].w + c * (k1_[i].w + 2.0 * k2_[i].w + 2.0 * k3_[i].w + k4_[i].w);
  }
  time_ += h;
}

void System::advance(double t_end, double h) {
  if (!(h > 0.0)) throw std::invalid_argument("ppsim::ref::System::advance: h must be > 0");
  const double t0 = time_;
  const double span = t_end - t0;
  if (!(span > 0.0)) return;
  // Tolerance so that a span that is a multiple of h up to rounding gives exactly span/h steps.
  const long steps = std::max(1L, static_cast<long>(std::ceil(span / h - 1e-9)));
  const double dt = span / static_cast<double>(steps);
  for (long i = 1; i <= steps; ++i) {
    step(dt);
    time_ = t0 + span * (static_cast<double>(i) / static_cast<double>(steps));
  }
  time_ = t_end;
}

Eigen::Vector3d System::pointPosition(int i, const Eigen::Vector3d& r_body) const {
  const Body& b = body(i);
  return b.position + b.attitude * r_body;
}

Eigen::Vector3d System::pointVelocity(int i, const Eigen::Vector3d& r_body) const {
  const Body& b = body(i);
  if (b.fixed) return Eigen::Vector3d::Zero();
  return b.velocity + (b.attitude * b.omega).cross(b.attitude * r_body);
}

double System::kineticEnergy() const {
  double T = 0.0;
  for (const Body& b : bodies_) {
    if (b.fixed) continue;
    T += 0.5 * b.mass * b.velocity.squaredNorm();
    T += 0.5 * b.omega.dot(b.inertia * b.omega);
  }
  return T;
}

double System::potentialEnergy() const {
  double V = 0.0;
  for (const Body& b : bodies_) {
    if (!b.fixed) V -= b.mass * gravity_.dot(b.position);
  }
  std::vector<State> s;
  loadState(s);
  std::vector<Eigen::Matrix3d> R;
  rotations(s, R);
  for (const Line& ln : lines_) {
    const double stretch = evalLine(ln, s, R).length - ln.free_length;
    if (!ln.tension_only || stretch > 0.0) V += 0.5 * ln.stiffness * stretch * stretch;
  }
  return V;
}

Eigen::Vector3d System::linearMomentum() const {
  Eigen::Vector3d P = Eigen::Vector3d::Zero();
  for (const Body& b : bodies_) {
    if (!b.fixed) P += b.mass * b.velocity;
  }
  return P;
}

Eigen::Vector3d System::angularMomentum(const Eigen::Vector3d& about) const {
  Eigen::Vector3d H = Eigen::Vector3d::Zero();
  for (const Body& b : bodies_) {
    if (b.fixed) continue;
    H += b.mass * (b.position - about).cross(b.velocity);
    H += b.attitude * (b.inertia * b.omega);  // spin: R J_B w_B
  }
  return H;
}

double System::lineTension(int i) const {
  std::vector<State> s;
  loadState(s);
  return evalLine(line(i), s).force;
}

double System::lineLength(int i) const {
  std::vector<State> s;
  loadState(s);
  return evalLine(line(i), s).length;
}

}  // namespace ppsim::ref
