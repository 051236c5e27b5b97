#include "tests/support/models.hpp"

#include <cmath>

#include "tests/support/builders.hpp"

namespace ppsim::test {

namespace {
Matrix3d randomInertia(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.5, 2.0), a(-M_PI, M_PI);
  const Vector3d pm(u(rng), u(rng), u(rng));
  // principal moments that satisfy the triangle inequality: I_k = sum of two positive numbers
  const Vector3d mom(pm[1] + pm[2], pm[0] + pm[2], pm[0] + pm[1]);
  const Matrix3d R = rotZ(a(rng)) * rotY(a(rng)) * rotX(a(rng));
  return R * mom.asDiagonal() * R.transpose();
}
}  // namespace

Model makeRandomTree(int n, unsigned seed, bool with_added_mass, bool with_locks) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), m(1.0, 10.0);
  Model model;
  for (int i = 0; i < n; ++i) {
    VirtualBody vb;
    vb.name = "vb" + std::to_string(i);
    if (i == 0) {
      vb.parent = -1;
      vb.type = VgcType::Cartesian;
    } else {
      vb.parent = std::uniform_int_distribution<int>(0, i - 1)(rng);
      const VgcType pt = model.vbodies[vb.parent].type;
      // alternate types; an euler child of an euler parent is allowed too
      const int k = (i + static_cast<int>(pt)) % 3;
      vb.type = k == 0 ? VgcType::Cable : k == 1 ? VgcType::Euler : VgcType::Cable;
      if (i % 5 == 4) vb.type = VgcType::Cartesian;
      vb.attach = Vector3d(u(rng), u(rng), u(rng));
      vb.mount = rotZ(u(rng)) * rotX(u(rng));
    }
    if (with_locks && i % 3 == 2) vb.locked[1] = true;
    model.vbodies.push_back(vb);
    RealBody b;
    b.name = "b" + std::to_string(i);
    b.vbody = i;
    b.mass = m(rng);
    b.com = Vector3d(u(rng), u(rng), u(rng)) * 0.5;
    b.inertia = randomInertia(rng);
    if (with_added_mass) {
      b.added_mass = randomInertia(rng) * 2.0;
      b.added_inertia = randomInertia(rng) * 0.5;
    }
    model.bodies.push_back(b);
  }
  model.finalize();
  return model;
}

State makeRandomState(const Model& m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), len(1.0, 3.0);
  State s(m);
  for (int i = 0; i < m.numVirtualBodies(); ++i) {
    const VgcType t = m.vbodies[i].type;
    for (int c = 0; c < 3; ++c) {
      s.q[3 * i + c] = (t == VgcType::Cable && c == 1) ? len(rng) : u(rng);
      s.qd[3 * i + c] = m.vbodies[i].locked[c] ? 0.0 : 2.0 * u(rng);
    }
  }
  s.t = 0.3;
  return s;
}

Model makeFig14bTree() {
  Model m;
  const int pos = addVirtualBody(m, "payload_pos", -1, VgcType::Cartesian);
  const int rot = addVirtualBody(m, "payload_rot", pos, VgcType::Euler);
  addBody(m, "payload", rot, 7500.0, Vector3d::Zero(), Vector3d(9000.0, 30000.0, 30000.0).asDiagonal());
  const int conf = addVirtualBody(m, "confluence", rot, VgcType::Cable, Vector3d(0.0, 0.6, 0.0));
  addBody(m, "fitting", conf, 20.0, Vector3d::Zero(), Matrix3d::Zero());
  const int mains = addVirtualBody(m, "mains_confluence", conf, VgcType::Cable);
  addBody(m, "mains_link", mains, 5.0, Vector3d::Zero(), Matrix3d::Zero());
  for (int k = 0; k < 4; ++k) {
    const int c = addVirtualBody(m, "main" + std::to_string(k + 1), mains, VgcType::Cable);
    addBody(m, "canopy" + std::to_string(k + 1), c, 120.0, Vector3d(0.0, 2.0, 0.0), Vector3d(400.0, 600.0, 400.0).asDiagonal());
  }
  const int dro = addVirtualBody(m, "drogues", conf, VgcType::Cable);
  addBody(m, "drogue_group", dro, 40.0, Vector3d(0.0, 0.5, 0.0), Vector3d(20.0, 30.0, 20.0).asDiagonal());
  for (int i = 2; i < m.numVirtualBodies(); ++i)
    m.lines.push_back(makeCableLine("line_" + m.vbodies[i].name, i, 2e5, 2e3, 10.0, true));
  m.finalize();
  return m;
}

Model makeCableChain(int n) {
  Model m;
  for (int i = 0; i < n; ++i) {
    addVirtualBody(m, "c" + std::to_string(i), i - 1, i == 0 ? VgcType::Cartesian : VgcType::Cable, Vector3d::Zero(),
                   i == 0 ? Matrix3d::Identity() : Matrix3d(rotX(0.3 * i)));
    addBody(m, "m" + std::to_string(i), i, 10.0 + i, Vector3d(0.0, 0.3, 0.0), Vector3d(2.0, 3.0, 2.0).asDiagonal());
    if (i > 0) m.lines.push_back(makeCableLine("l" + std::to_string(i), i, 1e4, 10.0, 2.0, true));
  }
  m.finalize();
  return m;
}

}  // namespace ppsim::test
