#include "core/config/units.hpp"

#include <map>

namespace ppsim {

namespace {

// The numeric keys whose value has one unit throughout.
const std::map<std::string, std::string> kUnits{
    {"simulation.end_time", "s"},
    {"simulation.step", "s"},
    {"simulation.output_interval", "s"},
    {"simulation.rtol", "1"},
    {"simulation.atol", "rad, m, rad/s, m/s"},  // one tolerance on every q and q̇
    {"simulation.max_step", "s"},
    {"environment.gravity", "m/s^2"},
    {"environment.gravitational_parameter", "m^3/s^2"},
    {"environment.planet_radius", "m"},
    {"environment.ground_altitude", "m"},
    {"environment.density", "kg/m^3"},
    {"environment.wind.constant", "m/s"},
    {"initial.velocity", "m/s"},
    {"virtual_body.attach", "m"},
    {"virtual_body.mount_deg", "deg"},
    {"body.mass", "kg"},
    {"body.com", "m"},
    {"body.inertia", "kg m^2"},
    {"body.added_mass", "kg"},
    {"body.added_inertia", "kg m^2"},
    {"body.position", "m"},
    {"body.velocity", "m/s"},
    {"body.attitude_deg", "deg"},
    {"body.body_rate_deg", "deg/s"},
    {"body.drag_area", "m^2"},
    {"body.center_of_pressure", "m"},
    {"body.aero.reference_area", "m^2"},
    {"body.aero.reference_length", "m"},
    {"body.aero.reference_point", "m"},
    {"body.aero.alpha_deg", "deg"},
    {"body.aero.axial", "1"},
    {"body.aero.normal", "1"},
    {"body.aero.moment", "1"},
    {"body.aero.cmq", "1/rad"},
    {"body.aero.clp", "1/rad"},
    {"line.stiffness", "N/m"},
    {"line.damping", "N s/m"},
    {"line.length", "m"},
    {"line.from.point", "m"},
    {"line.from.ground", "m"},
    {"line.to.point", "m"},
    {"line.to.ground", "m"},
    {"load.point", "m"},
    {"load.force", "N"},
    {"load.torque", "N m"},
    {"body.appear_offset", "m"},
    {"body.shape.box", "m"},
    {"body.shape.sphere", "m"},
    {"event.time", "s"},
    {"event.delay", "s"},
    {"event.altitude", "m"},
    {"event.force", "N"},
    {"event.speed", "m/s"},
    {"event.height", "m"},
    {"deployment.mass_per_length", "kg/m"},
    {"deployment.line_length", "m"},
    {"deployment.canopy_length", "m"},
    {"deployment.start_length", "m"},
    {"deployment.resistance", "N"},
    {"environment.wind.shear.wind_at_reference", "m/s"},
    {"environment.wind.shear.reference_height", "m"},
    {"environment.wind.shear.exponent", "1"},
    {"environment.wind.gust.start", "s"},
    {"environment.wind.gust.duration", "s"},
    {"environment.wind.gust.amplitude", "m/s"},
    {"environment.wind.turbulence.wind_speed_20ft", "m/s"},
    {"environment.wind.turbulence.airspeed", "m/s"},
    {"environment.wind.turbulence.reference_height", "m"},
    {"environment.wind.turbulence.sample_interval", "s"},
    {"environment.wind.turbulence.direction", "1"},
    {"line.breaking_strength", "N"},
    {"line.table.elongation", "m"},
    {"line.table.strain", "1"},
    {"line.table.force", "N"},
    {"contact.stiffness", "N/mⁿ"},
    {"contact.damping", "N s/m"},
    {"contact.exponent", "1"},
    {"contact.radius", "m"},
    {"contact.center", "m"},
    {"parachute.center_of_pressure", "m"},
    {"parachute.nominal_diameter", "m"},
    {"parachute.projected_diameter", "m"},
    {"parachute.reference_area", "m^2"},
    {"parachute.drag_area", "m^2"},
    {"parachute.drag_coefficient", "1"},
    {"parachute.axial_coefficient", "deg, 1"},
    {"parachute.normal_coefficient", "deg, 1"},
    {"parachute.moment_coefficient", "deg, 1"},
    {"parachute.cmq", "1/rad"},
    {"parachute.added_mass_axial", "1"},
    {"parachute.added_mass_normal", "1"},
    {"parachute.inflation_start", "s"},
    {"parachute.start_drag_area", "m^2"},
    {"parachute.fill_time", "s"},
    {"parachute.fill_constant", "1"},
    {"parachute.fill_exponent", "1"},
    {"parachute.overshoot", "1"},
    {"parachute.overshoot_decay", "s"},
    {"parachute.partial_fraction", "1"},
    {"parachute.reef.drag_area", "m^2"},
    {"parachute.reef.disreef_time", "s"},
    {"parachute.reef.fill_time", "s"},
    {"parachute.reef.fill_constant", "1"},
};

}  // namespace

std::string findConfigUnit(const std::string& key, int component, const std::string& vgc_type) {
  if (key.rfind("stage.", 0) == 0 && key != "stage.name")
    return findConfigUnit(key.substr(6), component, vgc_type);  // [[stage]] parts
  if (key == "environment.wind.profile") {                      // rows [height, vx, vz]
    if (component == 0) return "m";
    if (component == 1 || component == 2) return "m/s";
    return "m, m/s, m/s";
  }
  if (key == "virtual_body.q" || key == "virtual_body.qdot") {
    const std::string rate = key == "virtual_body.qdot" ? "/s" : "";
    if (vgc_type == "euler") return "deg" + rate;
    if (vgc_type == "cartesian") return "m" + rate;
    if (vgc_type == "cable" && component >= 0 && component <= 2) return (component == 1 ? "m" : "deg") + rate;
    return "deg" + rate + " or m" + rate + " per component";
  }
  const auto it = kUnits.find(key);
  return it == kUnits.end() ? "" : it->second;
}

}  // namespace ppsim
