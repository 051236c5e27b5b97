#include "core/config/parachute.hpp"

#include <cmath>

namespace ppsim::cfg {

const std::vector<std::string> kParachuteKeys{"name",
                                              "body",
                                              "axis",
                                              "center_of_pressure",
                                              "nominal_diameter",
                                              "projected_diameter",
                                              "reference_area",
                                              "drag_area",
                                              "drag_coefficient",
                                              "axial_coefficient",
                                              "normal_coefficient",
                                              "moment_coefficient",
                                              "cmq",
                                              "added_mass_axial",
                                              "added_mass_normal",
                                              "inflation_thrust",
                                              "initial_phase",
                                              "inflation_start",
                                              "start_drag_area",
                                              "fill_time",
                                              "fill_constant",
                                              "fill_basis",
                                              "fill_exponent",
                                              "overshoot",
                                              "overshoot_decay",
                                              "reef",
                                              "failure",
                                              "partial_fraction"};
const std::vector<std::string> kReefKeys{"drag_area", "disreef_time", "fill_time", "fill_constant", "fill_basis"};

namespace {

// fill_basis: "time" (t_f fixed at the filling's start) or "distance" (the canopy fills over n·D0 of air path).
FillBasis readFillBasis(const Reader& r, const std::string& fallback) {
  return r.choice("fill_basis", fallback, {"time", "distance"}) == "distance" ? FillBasis::Distance : FillBasis::Time;
}

// A coefficient table [[alpha_deg, value], ...]: angles in [0, 180] deg, strictly increasing.
CoefficientTable readTable(const Reader& r, const std::string& key) {
  CoefficientTable t;
  const toml::node* n = r.node(key);
  if (!n) return t;
  const std::string expected = "an array of [alpha_deg, value] rows, alpha in [0, 180] deg and increasing";
  const toml::array* rows = n->as_array();
  if (!rows || rows->empty()) r.fail(key, expected, describe(*n));
  for (std::size_t i = 0; i < rows->size(); ++i) {
    const toml::node& rn = *rows->get(i);
    const std::string at = r.full(key) + "[" + std::to_string(i) + "]";
    const toml::array* row = rn.as_array();
    if (!row || row->size() != 2) r.failAt(rn.source(), at, "a row [alpha_deg, value]", describe(rn));
    double v[2];
    for (std::size_t j = 0; j < 2; ++j) {
      const toml::node& e = *row->get(j);
      if (!e.is_number() || !std::isfinite(*e.value<double>()))
        r.failAt(e.source(), at + "[" + std::to_string(j) + "]", "a finite number", describe(e));
      v[j] = *e.value<double>();
    }
    if (!(v[0] >= 0.0 && v[0] <= 180.0)) r.failAt(rn.source(), at, "an angle of attack in [0, 180] deg", num(v[0]));
    if (!t.alpha.empty() && !(v[0] * kDeg > t.alpha.back()))
      r.failAt(rn.source(), at, "an angle above the previous row's " + num(t.alpha.back() / kDeg) + " deg", num(v[0]));
    t.alpha.push_back(v[0] * kDeg);
    t.value.push_back(v[1]);
  }
  return t;
}

// Size, coefficient tables, drag area and damping.
void readAerodynamics(const Reader& r, Parachute& p) {
  p.nominal_diameter = r.positive("nominal_diameter", std::nullopt, "m");
  p.projected_diameter = r.positive("projected_diameter", 2.0 / 3.0 * p.nominal_diameter, "m");
  p.reference_area = r.positive("reference_area", M_PI / 4.0 * p.nominal_diameter * p.nominal_diameter, "m^2");
  p.axial = readTable(r, "axial_coefficient");
  p.normal = readTable(r, "normal_coefficient");
  p.moment = readTable(r, "moment_coefficient");
  for (const char* key : {"normal_coefficient", "moment_coefficient"})
    if (r.has(key) && p.axial.empty())
      r.fail(key, std::string(key) + " only together with axial_coefficient", std::string(key) + " without axial_coefficient");
  if (r.has("drag_area") && r.has("drag_coefficient"))
    r.fail("drag_coefficient", "either drag_area or drag_coefficient, not both", "both");
  if (r.has("drag_area")) {
    p.drag_area = r.positive("drag_area", std::nullopt, "m^2, C_D S of the full canopy");
  } else if (r.has("drag_coefficient")) {
    p.drag_area = r.positive("drag_coefficient", std::nullopt, "1, C_D on reference_area") * p.reference_area;
  } else if (!p.axial.empty()) {
    p.drag_area = p.axial.at(0.0) * p.reference_area;
    if (!(p.drag_area > 0.0))
      r.fail("axial_coefficient", "C_A(0) > 0 (C_A(0) times reference_area is the full drag area when drag_area is absent)",
             "C_A(0) = " + num(p.axial.at(0.0)));
  } else {
    r.missing("drag_area", "drag_area or drag_coefficient (or an axial_coefficient table)");
  }
  p.cmq = r.number("cmq", 0.0, "a number [1/rad]");
  p.added_mass_axial = r.nonNegative("added_mass_axial", 0.0, "1, times rho V");
  p.added_mass_normal = r.nonNegative("added_mass_normal", 0.0, "1, times rho V");
  p.inflation_thrust = r.choice("inflation_thrust", "momentum", {"momentum", "paper"}) == "paper" ? InflationThrust::Paper
                                                                                                  : InflationThrust::Momentum;
}

// [[parachute.reef]]: the stages' order and their areas against the full canopy are finalizeParachutes' checks.
void readReef(const Reader& r, const std::string& file, Parachute& p) {
  const auto rtables = r.tables("reef");
  for (std::size_t i = 0; i < rtables.size(); ++i) {
    Reader s(file, *rtables[i], r.full("reef") + "[" + std::to_string(i) + "]", kReefKeys);
    ReefStage st;
    st.drag_area = s.positive("drag_area", std::nullopt, "m^2");
    st.disreef_time = s.positive("disreef_time", std::nullopt, "s after inflation start");
    if (s.has("fill_time") && s.has("fill_constant"))
      s.fail("fill_constant", "either fill_time or fill_constant, not both", "both");
    st.fill_time = s.has("fill_time") ? s.positive("fill_time", std::nullopt, "s") : 0.0;
    st.fill_constant = s.has("fill_constant") ? s.positive("fill_constant", std::nullopt, "1, t_f = n D0 / v") : 0.0;
    if (s.has("fill_basis")) st.fill_basis = readFillBasis(s, "time");  // a fill_time with "distance": finalizeParachutes
    p.reef.push_back(st);
  }
}

// The initial phase and, for a packed canopy, its filling and reefing.
void readInflation(const Reader& r, const std::string& file, Parachute& p) {
  const std::string phase = r.choice("initial_phase", "packed", {"packed", "inflated"});
  if (phase == "inflated") {
    p.initial_phase = CanopyPhase::Inflated;
    for (const char* key : {"inflation_start", "start_drag_area", "fill_time", "fill_constant", "fill_basis", "fill_exponent",
                            "overshoot", "overshoot_decay", "reef"})
      if (r.has(key))
        r.fail(key, std::string(key) + " only with initial_phase = \"packed\" (an inflated canopy does not fill)",
               std::string(key) + " with initial_phase = \"inflated\"");
    return;
  }
  if (r.has("inflation_start")) p.inflation_start = r.nonNegative("inflation_start", std::nullopt, "s");
  p.start_drag_area = r.nonNegative("start_drag_area", 0.0, "m^2");  // below drag_area: finalizeParachutes
  p.fill_basis = readFillBasis(r, "time");                           // a fill_time with "distance": finalizeParachutes
  if (r.has("fill_time") && r.has("fill_constant"))
    r.fail("fill_constant", "either fill_time or fill_constant, not both", "both");
  if (r.has("fill_time")) {
    p.fill_time = r.positive("fill_time", std::nullopt, "s");
  } else if (r.has("fill_constant")) {
    p.fill_constant = r.positive("fill_constant", std::nullopt, "1, t_f = n D0 / v");
  } else if (p.fill_basis == FillBasis::Distance) {
    r.missing("fill_constant", "fill_constant (the filling distance n·D0) for a canopy that fills by distance");
  } else {
    r.missing("fill_time", "fill_time or fill_constant for a canopy that starts packed");
  }
  p.fill_exponent = r.number("fill_exponent", 1.0, "a number >= 1");  // >= 1: finalizeParachutes
  p.overshoot = r.nonNegative("overshoot", 0.0, "1, of the filling's drag-area increase");
  if (p.overshoot > 0.0) {
    p.overshoot_decay = r.positive("overshoot_decay", std::nullopt, "s");
  } else if (r.has("overshoot_decay")) {
    r.fail("overshoot_decay", "overshoot_decay only with overshoot > 0", "overshoot_decay without an overshoot");
  }
  readReef(r, file, p);
}

// failure and partial_fraction (docs/config.md, "Failure modes"). partial_fraction may be written with any
// mode (a study that switches a canopy between modes keeps it in the file) and is used by "partial" only.
void readFailure(const Reader& r, Parachute& p) {
  const std::string mode = r.choice("failure", "none", {"none", "no_inflation", "skip_reef", "partial"});
  p.failure = mode == "no_inflation" ? ParachuteFailure::NoInflation
              : mode == "skip_reef"  ? ParachuteFailure::SkipReef
              : mode == "partial"    ? ParachuteFailure::Partial
                                     : ParachuteFailure::None;
  if (p.failure == ParachuteFailure::Partial && !r.has("partial_fraction"))
    r.missing("partial_fraction",
              "partial_fraction (the fraction of the full drag area reached, in (0, 1]) with failure = \"partial\"");
  if (r.has("partial_fraction")) {
    p.partial_fraction = r.positive("partial_fraction", std::nullopt, "1, a fraction of drag_area in (0, 1]");
    if (p.partial_fraction > 1.0)
      r.fail("partial_fraction", "a fraction of the full drag area in (0, 1]", num(p.partial_fraction));
  }
  if (p.initial_phase != CanopyPhase::Packed &&
      (p.failure == ParachuteFailure::NoInflation || p.failure == ParachuteFailure::SkipReef))
    r.fail("failure", "failure = \"" + mode + "\" only with initial_phase = \"packed\" (it fails as it opens)", inQuotes(mode));
  if (p.failure == ParachuteFailure::SkipReef && p.reef.empty())
    r.fail("failure", "failure = \"skip_reef\" only on a canopy with reef stages ([[parachute.reef]])",
           "\"skip_reef\" without one");
}

}  // namespace

void readParachutes(const Reader& top, const std::string& file, Model& m, const std::map<std::string, int>& bindex) {
  const auto ptables = top.tables("parachute");
  std::map<std::string, int> pindex;  // parachute name → index
  for (std::size_t k = 0; k < ptables.size(); ++k) {
    Reader r(file, *ptables[k], top.full("parachute") + "[" + std::to_string(k) + "]", kParachuteKeys);
    Parachute p;
    p.name = r.name();
    if (pindex.count(p.name))
      r.fail("name", "a name no other parachute has",
             inQuotes(p.name) + ", already parachute[" + std::to_string(pindex[p.name]) + "]");
    const std::string bn = r.string("body", std::nullopt, "the name of a [[body]]");  // one canopy per body: finalizeParachutes
    const auto it = bindex.find(bn);
    if (it == bindex.end()) {
      const auto known = namesOf(bindex);
      r.fail("body", "the name of a [[body]] (" + join(known, ", ", true) + ")", inQuotes(bn) + didYouMean(bn, known));
    }
    p.body = it->second;
    p.axis =
        r.vec3("axis", Vector3d::UnitY(), "body axes, from the riser attachment to the canopy");  // non-zero: finalizeParachutes
    p.center_of_pressure = m.bodies[static_cast<std::size_t>(p.body)].com +
                           r.vec3("center_of_pressure", Vector3d::Zero(), "m, from the body's CoM, body axes");
    readAerodynamics(r, p);
    readInflation(r, file, p);
    readFailure(r, p);
    pindex[p.name] = static_cast<int>(k);
    m.parachutes.push_back(p);
  }
}

}  // namespace ppsim::cfg
