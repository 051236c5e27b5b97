// [[deployment]]: a bag paying out lines and canopy along a cable VGC (docs/config.md, core/deployment.hpp).
#include "core/config/deployment.hpp"

#include <algorithm>
#include <stdexcept>

namespace ppsim::cfg {

const std::vector<std::string>& deploymentKeys() {
  static const std::vector<std::string> keys{"name",          "bag",          "parent",     "mass_per_length", "line_length",
                                             "canopy_length", "start_length", "resistance", "thrust_on",       "inflate"};
  return keys;
}

namespace {

std::vector<std::string> bodyNames(const Model& m) {
  std::vector<std::string> out;
  for (const RealBody& b : m.bodies) out.push_back(b.name);
  return out;
}

int findIndex(const std::vector<std::string>& names, const std::string& n) {
  const auto it = std::find(names.begin(), names.end(), n);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

// The default parent: the first body on the nearest virtual body above the cable that carries one; -1 (the
// ground) when there is none.
int findDefaultParent(const Model& m, int cable) {
  for (int v = m.vbodies[static_cast<std::size_t>(cable)].parent; v >= 0; v = m.vbodies[static_cast<std::size_t>(v)].parent)
    if (!m.bodies_on[static_cast<std::size_t>(v)].empty()) return m.bodies_on[static_cast<std::size_t>(v)].front();
  return -1;
}

}  // namespace

void readDeployments(const Reader& top, const std::string& file, LoadedModel& out) {
  Model& m = out.model;
  const auto tables = top.tables("deployment");
  if (tables.empty()) return;
  const std::vector<std::string> bodies = bodyNames(m);
  std::vector<std::string> names, parachutes;
  for (const Parachute& p : m.parachutes) parachutes.push_back(p.name);
  for (std::size_t k = 0; k < tables.size(); ++k) {
    const Reader r(file, *tables[k], "deployment[" + std::to_string(k) + "]", deploymentKeys());
    Deployment dp;
    dp.name = r.name();
    if (const int j = findIndex(names, dp.name); j >= 0)
      r.fail("name", "a name no other deployment has", inQuotes(dp.name) + ", already deployment[" + std::to_string(j) + "]");

    // The bag and its cable.
    const std::string bn = r.string("bag", std::nullopt, "the name of a [[body]]");
    dp.bag = findIndex(bodies, bn);
    if (dp.bag < 0)
      r.fail("bag", "the name of a [[body]] (" + join(bodies, ", ", true) + ")", inQuotes(bn) + didYouMean(bn, bodies));
    const RealBody& bag = m.bodies[static_cast<std::size_t>(dp.bag)];
    const VirtualBody& cable = m.vbodies[static_cast<std::size_t>(bag.vbody)];
    if (cable.type != VgcType::Cable)
      r.fail("bag", "a body riding a cable virtual body (its d is the pay-out coordinate)",
             inQuotes(bn) + ", on the " + vgcTypeName(cable.type) + " virtual body " + inQuotes(cable.name));
    if (cable.locked[1])
      r.fail("bag", "a body riding a cable virtual body whose d is free",
             inQuotes(bn) + ", on " + inQuotes(cable.name) + " whose d is locked");
    for (std::size_t j = 0; j < m.deployments.size(); ++j)
      if (m.deployments[j].bag == dp.bag)
        r.fail("bag", "a bag no other deployment has",
               inQuotes(bn) + ", already the bag of deployment[" + std::to_string(j) + "]");

    // The parent: a body above the cable, or the ground.
    if (r.has("parent")) {
      const std::string pn = r.string("parent", std::nullopt, "the name of a [[body]] or \"ground\"");
      std::vector<std::string> above{"ground"};
      const auto& anc = m.ancestors[static_cast<std::size_t>(bag.vbody)];
      for (const RealBody& b : m.bodies)
        if (b.vbody != bag.vbody && std::find(anc.begin(), anc.end(), b.vbody) != anc.end()) above.push_back(b.name);
      const std::string expected =
          "\"ground\" or a [[body]] on a virtual body above the bag's cable (" + join(above, ", ", true) + ")";
      if (pn != "ground") {
        dp.parent = findIndex(bodies, pn);
        if (dp.parent < 0) r.fail("parent", expected, inQuotes(pn) + didYouMean(pn, bodies));
        if (findIndex(above, pn) < 0) r.fail("parent", expected, inQuotes(pn) + ", which is not above " + inQuotes(cable.name));
      }
    } else {
      dp.parent = findDefaultParent(m, bag.vbody);
    }

    // Lengths, mass, resistance.
    dp.mass_per_length = r.positive("mass_per_length", std::nullopt, "kg/m");
    dp.line_length = r.positive("line_length", std::nullopt, "m");
    dp.canopy_length = r.nonNegative("canopy_length", 0.0, "m");
    dp.start_length = r.nonNegative("start_length", out.initial_state.q[3 * bag.vbody + 1], "m");
    dp.resistance = r.nonNegative("resistance", 0.0, "N");
    dp.thrust_on = r.choice("thrust_on", "bag", {"bag", "parent"}) == "parent" ? DeploymentThrust::Parent : DeploymentThrust::Bag;
    const double paid = dp.mass_per_length * dp.fullLength();
    if (!(bag.mass > paid))
      r.fail("mass_per_length",
             "a mass per length whose m̄ (line_length + canopy_length) stays below the bag's mass of " + num(bag.mass) + " kg",
             num(dp.mass_per_length) + " kg/m, which pays out " + num(paid) + " kg");
    if (const int l = m.cable_line_of[static_cast<std::size_t>(bag.vbody)]; l >= 0) {
      const Line& line = m.lines[static_cast<std::size_t>(l)];
      const double full = dp.start_length + dp.fullLength();
      if (std::abs(line.length - full) > 1e-9 * std::max(1.0, full))
        r.fail("line_length",
               "a pay-out that ends where line[" + std::to_string(l) + "] (" + inQuotes(line.name) +
                   ") along the same cable stretches: start_length + line_length + canopy_length = its length " +
                   num(line.length) + " m",
               num(full) + " m");
    }

    // The canopy whose inflation starts at line stretch.
    if (r.has("inflate")) {
      const std::string pn = r.string("inflate", std::nullopt, "the name of a [[parachute]]");
      dp.inflate = findIndex(parachutes, pn);
      const std::string expected = "the name of the [[parachute]] whose canopy is the bag " + inQuotes(bn);
      if (dp.inflate < 0)
        r.fail("inflate",
               expected + (parachutes.empty() ? std::string(" (there is none)") : " (" + join(parachutes, ", ", true) + ")"),
               inQuotes(pn) + didYouMean(pn, parachutes));
      const Parachute& pc = m.parachutes[static_cast<std::size_t>(dp.inflate)];
      if (pc.body != dp.bag)
        r.fail("inflate", expected,
               inQuotes(pn) + ", the canopy of " + inQuotes(m.bodies[static_cast<std::size_t>(pc.body)].name));
      if (pc.initial_phase != CanopyPhase::Packed || std::isfinite(pc.inflation_start))
        r.fail("inflate", "a parachute that starts packed and has no inflation_start (the deployment starts its inflation)",
               inQuotes(pn) + (pc.initial_phase != CanopyPhase::Packed
                                   ? ", which starts inflated"
                                   : ", with inflation_start = " + num(pc.inflation_start) + " s"));
    }
    names.push_back(dp.name);
    m.deployments.push_back(dp);
  }
  try {
    finalizeDeployments(m);
  } catch (const std::invalid_argument& e) {  // the checks above should have caught it first
    throw ConfigError(file + ": " + e.what());
  }
}

}  // namespace ppsim::cfg
