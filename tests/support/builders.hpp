// Small builders for models assembled in code by the tests: one virtual body, real body or line at a time,
// empty initial conditions, and a fixed-step run loop with a sampling callback.
#pragma once
#include <array>
#include <functional>
#include <string>

#include "core/initial.hpp"
#include "core/model.hpp"
#include "core/simulator.hpp"

namespace ppsim::test {

// Appends a virtual body to m and returns its index.
int addVirtualBody(Model& m, const std::string& name, int parent, VgcType type, const Vector3d& attach = Vector3d::Zero(),
                   const Matrix3d& mount = Matrix3d::Identity(), const std::array<bool, 3>& locked = {});
// Appends a real body (no apparent mass) riding on virtual body `vbody` and returns its index.
int addBody(Model& m, const std::string& name, int vbody, double mass, const Vector3d& com, const Matrix3d& inertia);
// A line along the cable VGC `vbody` (Eq. 18).
Line makeCableLine(const std::string& name, int vbody, double k, double c, double l0, bool tension_only);
// A two-point line from a to b (Eqs. 28-31).
Line makePointLine(const std::string& name, const Endpoint& a, const Endpoint& b, double k, double c, double l0,
                   bool tension_only);
// Initial conditions with one default (not given) entry per real and virtual body.
InitialConditions makeEmptyInitialConditions(const Model& m);
// nsteps fixed steps of sim; `each(sim, k)` runs at k = 0, after every `every`-th step and after the last.
void runSteps(Simulator& sim, long nsteps, long every, const std::function<void(Simulator&, long)>& each);

}  // namespace ppsim::test
