#include "core/contact.hpp"

#include <algorithm>
#include <cmath>

#include "core/forces.hpp"
#include "core/kinematics.hpp"

namespace ppsim {

int countContactPairs(const Model& model) {
  int n = 0;
  for (const Contact& c : model.contacts) {
    const int k = static_cast<int>(c.bodies.size());
    n += k * (k - 1) / 2;
  }
  return n;
}

namespace {

// Eq. (24) at an overlap δ ≥ 0, from one power: the push F = max(K δⁿ + D δ̇, 0), its elastic part K δⁿ and the
// elastic potential K δⁿ⁺¹ / (n + 1).
struct ContactTerms {
  double force, elastic, potential;
};
ContactTerms findContactTerms(const Contact& contact, double depth, double rate) {
  const double f_el = contact.stiffness * std::pow(depth, contact.exponent);
  return {std::max(f_el + contact.damping * rate, 0.0), f_el, f_el * depth / (contact.exponent + 1.0)};
}

}  // namespace

double findContactForce(const Contact& contact, double depth, double rate) {
  if (!(depth >= 0.0)) return 0.0;  // in contact from δ = 0 on: a collision starting at touch feels D·δ̇ at once
  return findContactTerms(contact, depth, rate).force;  // the canopies push, never pull
}

double findContactPotential(const Contact& contact, double depth) {
  if (!(depth > 0.0)) return 0.0;
  return findContactTerms(contact, depth, 0.0).potential;
}

namespace {

void applyContactPair(const Model& model, Data& data, const Contact& contact, int a, int b, int k) {
  const RealBody& A = model.bodies[a];
  const RealBody& B = model.bodies[b];
  const double ra = data.body.contact_radius[a], rb = data.body.contact_radius[b];
  const PointKinematics pa = findPointKinematics(data, A.vbody, A.contact_center);
  const PointKinematics pb = findPointKinematics(data, B.vbody, B.contact_center);
  const Vector3d d = pb.p - pa.p;
  const double dist = d.norm();
  const Vector3d u = dist > 0.0 ? Vector3d(d / dist) : Vector3d::Zero();  // the direction of collision
  const double separation_rate = u.dot(pb.v - pa.v);
  const double depth = ra + rb - dist;
  const double rate = data.body.contact_radius_rate[a] + data.body.contact_radius_rate[b] - separation_rate;
  auto& fd = data.forces;
  fd.contact_depth[static_cast<std::size_t>(k)] = depth;
  fd.contact_rate[static_cast<std::size_t>(k)] = rate;
  if (!(depth >= 0.0)) {  // apart
    fd.contact_force[static_cast<std::size_t>(k)] = 0.0;
    return;
  }
  const ContactTerms ct = findContactTerms(contact, depth, rate);
  const double f = ct.force;
  fd.contact_force[static_cast<std::size_t>(k)] = f;
  // Eq. (25): F acts at the contact point C, so its torque about each centre of mass is (r_C − r_J) × F;
  // Eq. (26): addPointForce maps it through the partial velocities of C.
  const Vector3d c = pa.p + (ra - 0.5 * depth) * u;
  addPointForce(data, A.vbody, c - data.kin.p[A.vbody], -f * u);
  addPointForce(data, B.vbody, c - data.kin.p[B.vbody], f * u);
  // The forces' power is f·u·(v_b − v_a) (C − c_a and C − c_b lie along u, so the spin adds none); the
  // elastic potential changes at K δⁿ δ̇. What is left is non-conservative.
  fd.potential += ct.potential;
  fd.power_nc += f * separation_rate + ct.elastic * rate;
}

}  // namespace

void applyContacts(const Model& model, Data& data, const State& /*state*/) {
  int k = 0;
  for (const Contact& c : model.contacts) {
    const int nb = static_cast<int>(c.bodies.size());
    for (int i = 0; i < nb; ++i)
      for (int j = i + 1; j < nb; ++j) applyContactPair(model, data, c, c.bodies[i], c.bodies[j], k++);
  }
}

}  // namespace ppsim
