// [body.aero]: a payload's coefficient tables against the angle of attack and its rate damping.
#include "core/config/body_aero.hpp"

#include <cmath>

namespace ppsim::cfg {

const std::vector<std::string>& bodyAeroKeys() {
  static const std::vector<std::string> keys{
      "reference_area", "reference_length", "axis", "reference_point", "alpha_deg", "axial", "normal", "moment", "cmq", "clp"};
  return keys;
}

void readBodyAero(const std::string& file, const Reader& r, const RealBody& b, Model& m) {
  const toml::table* t = r.table("aero", "a table [body.aero] { reference_area = .., alpha_deg = [..], axial = [..], … }");
  if (!t) return;
  for (const char* key : {"drag_area", "center_of_pressure"})
    if (r.has(key))
      r.fail(key, "either drag_area (with center_of_pressure) or an aero table, not both",
             std::string(key) + " together with " + r.full("aero"));
  const Reader a(file, *t, r.full("aero"), bodyAeroKeys());
  BodyAero ba;
  ba.name = b.name;
  ba.vbody = b.vbody;
  ba.reference_area = a.positive("reference_area", std::nullopt, "m^2, S");
  ba.reference_length = a.positive("reference_length", std::nullopt, "m, L");
  ba.axis = a.vec3("axis", Vector3d::UnitX(), "body axes, the nose: the angle of attack is measured from it");
  if (!(ba.axis.norm() > 0.0)) a.fail("axis", "a non-zero vector", "the zero vector");
  ba.axis.normalize();
  ba.point = b.com + a.vec3("reference_point", Vector3d::Zero(), "m, from the body's CoM, body axes");
  // The columns: alpha_deg, and C_A (required), C_N, C_m (optional) of as many rows.
  const std::vector<double> alpha = a.numbers("alpha_deg", true, "deg, in [0, 180], increasing");
  for (std::size_t i = 0; i < alpha.size(); ++i) {
    const std::string at = a.full("alpha_deg") + "[" + std::to_string(i) + "]";
    if (!(alpha[i] >= 0.0 && alpha[i] <= 180.0))
      a.failAt(a.elementRegion("alpha_deg", i), at, "an angle of attack in [0, 180] deg", num(alpha[i]));
    if (i > 0 && !(alpha[i] > alpha[i - 1]))
      a.failAt(a.elementRegion("alpha_deg", i), at, "an angle above the previous one (" + num(alpha[i - 1]) + " deg)",
               num(alpha[i]));
  }
  const auto column = [&](const char* key, bool required, CoefficientTable& table) {
    const std::vector<double> v = a.numbers(key, required, "1, one per alpha_deg row");
    if (v.empty()) return;
    if (v.size() != alpha.size())
      a.fail(key, "as many values as alpha_deg has rows (" + std::to_string(alpha.size()) + ")", std::to_string(v.size()));
    for (double x : alpha) table.alpha.push_back(x * kDeg);
    table.value = v;
  };
  column("axial", true, ba.axial);
  column("normal", false, ba.normal);
  column("moment", false, ba.moment);
  ba.cmq = a.number("cmq", 0.0, "a number [1/rad]");
  ba.clp = a.number("clp", 0.0, "a number [1/rad]");
  m.body_aero.push_back(ba);
}

}  // namespace ppsim::cfg
