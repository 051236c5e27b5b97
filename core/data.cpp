#include "core/data.hpp"

#include "core/contact.hpp"

namespace ppsim {

KinematicsData::KinematicsData(int n)
    : R(n, Matrix3d::Identity()),
      p(n, Vector3d::Zero()),
      v(n, Vector3d::Zero()),
      w(n, Vector3d::Zero()),
      sigma(n, Vector3d::Zero()),
      eta(n, Vector3d::Zero()),
      r_a(n, Vector3d::Zero()),
      r_h(n, Vector3d::Zero()),
      S(n, Matrix63d::Zero()),
      S_J(n, Matrix63d::Zero()),
      c(n, Vector6d::Zero()),
      c_J(n, Vector6d::Zero()),
      cos_singular(n, 1.0) {}

PartialsData::PartialsData(int n) : alpha(n, Matrix3Xd::Zero(3, 3 * n)), beta(n, Matrix3Xd::Zero(3, 3 * n)) {}

ForceData::ForceData(int n, int nlines, int npairs)
    : wrench(n, Vector6d::Zero()),
      tau(Eigen::VectorXd::Zero(3 * n)),
      line_length(nlines, 0.0),
      line_rate(nlines, 0.0),
      line_tension(nlines, 0.0),
      contact_depth(npairs, 0.0),
      contact_rate(npairs, 0.0),
      contact_force(npairs, 0.0) {}

DynamicsData::DynamicsData(int n)
    : lambda(Eigen::MatrixXd::Zero(3 * n, 3 * n)),
      mu(Eigen::VectorXd::Zero(3 * n)),
      llt(3 * n),
      Ia(n, Matrix6d::Zero()),
      pa(n, Vector6d::Zero()),
      U(n, Matrix63d::Zero()),
      Dinv(n, Matrix3d::Zero()),
      u(n, Vector3d::Zero()),
      A_J(n, Vector6d::Zero()),
      A(n, Vector6d::Zero()),
      M_J(n, Matrix6d::Zero()),
      bias(n, Vector6d::Zero()),
      qdd(Eigen::VectorXd::Zero(3 * n)) {}

BodyData::BodyData(const Model& m) {
  for (const RealBody& rb : m.bodies) {
    mass.push_back(rb.mass);
    added_mass.push_back(rb.added_mass);
    added_inertia.push_back(rb.added_inertia);
    added_wrench.push_back(Vector6d::Zero());
    contact_radius.push_back(rb.contact_radius);
    contact_radius_rate.push_back(0.0);
  }
}

Data::Data(const Model& m)
    : body(m),
      canopies(m.parachutes.size()),
      kin(m.numVirtualBodies()),
      partials(m.numVirtualBodies()),
      forces(m.numVirtualBodies(), static_cast<int>(m.lines.size()), countContactPairs(m)),
      dyn(m.numVirtualBodies()) {}

}  // namespace ppsim
