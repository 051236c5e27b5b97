#include "tests/support/builders.hpp"

namespace ppsim::test {

int addVirtualBody(Model& m, const std::string& name, int parent, VgcType type, const Vector3d& attach, const Matrix3d& mount,
                   const std::array<bool, 3>& locked) {
  VirtualBody vb;
  vb.name = name;
  vb.parent = parent;
  vb.type = type;
  vb.attach = attach;
  vb.mount = mount;
  vb.locked = locked;
  m.vbodies.push_back(vb);
  return m.numVirtualBodies() - 1;
}

int addBody(Model& m, const std::string& name, int vbody, double mass, const Vector3d& com, const Matrix3d& inertia) {
  RealBody b;
  b.name = name;
  b.vbody = vbody;
  b.mass = mass;
  b.com = com;
  b.inertia = inertia;
  m.bodies.push_back(b);
  return static_cast<int>(m.bodies.size()) - 1;
}

Line makeCableLine(const std::string& name, int vbody, double k, double c, double l0, bool tension_only) {
  Line l;
  l.name = name;
  l.cable_vbody = vbody;
  l.stiffness = k;
  l.damping = c;
  l.length = l0;
  l.tension_only = tension_only;
  return l;
}

Line makePointLine(const std::string& name, const Endpoint& a, const Endpoint& b, double k, double c, double l0,
                   bool tension_only) {
  Line l;
  l.name = name;
  l.a = a;
  l.b = b;
  l.stiffness = k;
  l.damping = c;
  l.length = l0;
  l.tension_only = tension_only;
  return l;
}

InitialConditions makeEmptyInitialConditions(const Model& m) {
  InitialConditions ic;
  ic.bodies.resize(m.bodies.size());
  ic.vbodies.resize(m.vbodies.size());
  return ic;
}

void runSteps(Simulator& sim, long nsteps, long every, const std::function<void(Simulator&, long)>& each) {
  each(sim, 0);
  for (long s = 1; s <= nsteps; ++s) {
    sim.step();
    if (s % every == 0 || s == nsteps) each(sim, s);
  }
}

}  // namespace ppsim::test
