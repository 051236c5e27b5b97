#include "core/config/config.hpp"
#include "core/config/table.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iomanip>
#include <map>
#include <optional>
#include <sstream>

#include <toml++/toml.h>

#include "core/dynamics.hpp"
#include "core/config/body_aero.hpp"
#include "core/config/events.hpp"
#include "core/config/contact.hpp"
#include "core/config/deployment.hpp"
#include "core/config/locate.hpp"
#include "core/config/parachute.hpp"
#include "core/config/reader.hpp"
#include "core/errors.hpp"

namespace ppsim {

using namespace cfg;

namespace {

// The keys each table accepts; docs/config.md lists them in this order (configKeys() lets a test check).
const std::vector<std::string> kTopKeys{"simulation", "environment", "initial", "virtual_body", "body",  "line", "load",
                                        "parachute",  "deployment",  "contact", "event",        "stage", "phase"};
const std::vector<std::string> kSimulationKeys{"end_time", "step", "output_interval", "integrator",     "solver",
                                               "rtol",     "atol", "max_step",        "event_location", "event_samples"};
const std::vector<std::string> kEnvironmentKeys{
    "gravity", "gravity_model", "gravitational_parameter", "planet_radius", "atmosphere", "ground_altitude", "density", "wind"};
const std::vector<std::string> kWindKeys{"constant", "profile", "shear", "gust", "turbulence"};
const std::vector<std::string> kShearKeys{"wind_at_reference", "reference_height", "exponent"};
const std::vector<std::string> kGustKeys{"start", "duration", "amplitude"};
const std::vector<std::string> kTurbulenceKeys{"wind_speed_20ft", "airspeed",  "reference_height",
                                               "sample_interval", "direction", "seed"};
const std::vector<std::string> kInitialKeys{"velocity"};
const std::vector<std::string> kVirtualBodyKeys{"name", "parent", "type", "attach", "mount_deg", "lock", "q", "qdot"};
const std::vector<std::string> kBodyKeys{
    "name",       "virtual_body",  "mass",         "com",           "inertia",   "added_mass",         "added_inertia",
    "position",   "velocity",      "attitude_deg", "body_rate_deg", "drag_area", "center_of_pressure", "aero",
    "appears_at", "appear_offset", "shape"};
const std::vector<std::string> kBodyShapeKeys{"box", "sphere"};
const std::vector<std::string> kLineKeys{"name",    "along",  "from",         "to",    "stiffness",
                                         "damping", "length", "tension_only", "table", "breaking_strength"};
const std::vector<std::string> kEndpointKeys{"body", "point", "ground"};
const std::vector<std::string> kLoadKeys{"name", "body", "point", "force", "torque", "frame"};
const std::vector<std::string> kIntegrators{"rk4", "dopri5", "cvode"};

}  // namespace

const std::vector<std::string>& modelSectionKeys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> out;
    for (const auto& k : kTopKeys)
      if (k != "simulation" && k != "environment" && k != "initial" && k != "stage" && k != "phase") out.push_back(k);
    return out;
  }();
  return keys;
}

const std::vector<std::string>& configKeys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> out;
    auto add = [&](const std::string& prefix, const std::vector<std::string>& ks) {
      for (const auto& k : ks)
        if (!(prefix == "line" && (k == "from" || k == "to"))) out.push_back(prefix + "." + k);
    };
    add("simulation", kSimulationKeys);
    add("environment", kEnvironmentKeys);
    add("environment.wind", kWindKeys);
    add("environment.wind.shear", kShearKeys);
    add("environment.wind.gust", kGustKeys);
    add("environment.wind.turbulence", kTurbulenceKeys);
    add("initial", kInitialKeys);
    add("virtual_body", kVirtualBodyKeys);
    add("body", kBodyKeys);
    add("body.aero", bodyAeroKeys());
    add("body.shape", kBodyShapeKeys);
    add("line", kLineKeys);
    add("line.from", kEndpointKeys);
    add("line.to", kEndpointKeys);
    add("line.table", lineTableKeys());
    add("load", kLoadKeys);
    add("event", eventKeys());
    out.push_back("stage.name");
    for (const char* k : {"name", "start", "end", "start_pick", "end_pick"}) out.push_back(std::string("phase.") + k);
    add("contact", contactKeys());
    add("parachute", kParachuteKeys);
    add("parachute.reef", kReefKeys);
    add("deployment", deploymentKeys());
    return out;
  }();
  return keys;
}

LoadedModel loadModelString(const std::string& text, const std::string& name) {
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    throw ConfigError(where(name, e.source()) + ": TOML syntax error: " + std::string(e.description()));
  }
  return loadModelTable(root, text, name);
}

namespace {

void readSimulation(const Reader& top, const std::string& file, SimulationSettings& s) {
  const toml::table* t = top.table("simulation", "a table [simulation]");
  if (!t) top.missing("simulation", "a table [simulation] with at least end_time");
  Reader r(file, *t, "simulation", kSimulationKeys);
  s.end_time = r.positive("end_time", std::nullopt, "s");
  s.step = r.positive("step", 1e-4, "s");
  if (s.step > s.end_time) r.fail("step", "a step no longer than simulation.end_time = " + num(s.end_time) + " s", num(s.step));
  s.output_interval = r.positive("output_interval", 0.01, "s");
  if (s.output_interval < s.step)
    r.fail("output_interval", "an interval of at least one step (simulation.step = " + num(s.step) + " s)",
           num(s.output_interval));
  s.integrator = r.choice("integrator", "rk4", kIntegrators);
  if (s.integrator == "rk4")
    for (const char* key : {"rtol", "atol", "max_step"})
      if (r.has(key))
        r.fail(key, std::string(key) + " only with an adaptive integrator (\"dopri5\" or \"cvode\")",
               std::string(key) + " with " + inQuotes(s.integrator));
  s.rtol = r.positive("rtol", s.rtol, "1, relative error per step");
  s.atol = r.positive("atol", s.atol, "units of q and q̇, absolute error per step");
  s.max_step = r.positive("max_step", s.max_step, "s");
  if (s.max_step < 1e-9)  // dopri5 fails a step below h_min = 1e-12 s; a largest step this small is a typo
    r.fail("max_step", "a largest step of at least 1e-9 s", num(s.max_step) + " s");
  using EL = SimulationSettings::EventLocation;
  const std::string loc = r.choice("event_location", "auto", {"auto", "rate_bound", "sampled", "step_ends"});
  s.event_location = loc == "rate_bound"  ? EL::RateBound
                     : loc == "sampled"   ? EL::Sampled
                     : loc == "step_ends" ? EL::StepEnds
                                          : EL::Auto;
  if (r.has("event_samples") && s.event_location != EL::Sampled)
    r.fail("event_samples", "event_samples only with event_location = \"sampled\"", "event_samples with " + inQuotes(loc));
  const double samples = r.number("event_samples", 8.0, "an integer number of pieces per step, 2 to 1000");
  if (samples != std::floor(samples) || samples < 2.0 || samples > 1000.0)
    r.fail("event_samples", "an integer number of pieces per step, 2 to 1000", num(samples));
  s.event_samples = static_cast<int>(samples);
  s.solver =
      r.choice("solver", "articulated", {"articulated", "reference"}) == "reference" ? Solver::Reference : Solver::Articulated;
}

// environment.wind.profile: [height, vx, vz] rows, heights increasing.
void readWindProfile(const Reader& w, WindField& wind) {
  const toml::node* pn = w.node("profile");
  if (!pn) return;
  const std::string expected = "an array of [height m, vx m/s, vz m/s] rows, heights increasing";
  const toml::array* rows = pn->as_array();
  if (!rows || rows->empty()) w.fail("profile", expected, describe(*pn));
  std::vector<WindProfileRow> table;
  for (std::size_t i = 0; i < rows->size(); ++i) {
    const toml::array* row = rows->get(i)->as_array();
    const std::string at = "environment.wind.profile[" + std::to_string(i) + "]";
    if (!row || row->size() != 3) w.failAt(rows->get(i)->source(), at, "[height, vx, vz]", describe(*rows->get(i)));
    double v[3];
    for (std::size_t j = 0; j < 3; ++j) {
      const toml::node& e = *row->get(j);
      if (!e.is_number() || !std::isfinite(*e.value<double>())) w.failAt(e.source(), at, "finite numbers", describe(e));
      v[j] = *e.value<double>();
    }
    if (!table.empty() && !(v[0] > table.back().height))
      w.failAt(rows->get(i)->source(), at, "a height above the previous row's " + num(table.back().height) + " m", num(v[0]));
    table.push_back({v[0], v[1], v[2]});
  }
  wind.profile.emplace(table);
}

// environment.wind.turbulence: Dryden, over the run's end_time.
void readTurbulence(const Reader& w, const std::string& file, double end_time, WindField& wind) {
  const toml::table* tt = w.table("turbulence", "a table { wind_speed_20ft = .., airspeed = .., … }");
  if (!tt) return;
  Reader tr(file, *tt, "environment.wind.turbulence", kTurbulenceKeys);
  DrydenParameters dp;
  dp.wind_speed_20ft = tr.nonNegative("wind_speed_20ft", std::nullopt, "m/s");
  dp.airspeed = tr.positive("airspeed", std::nullopt, "m/s, the speed that carries the frozen field past the system");
  dp.reference_height = tr.positive("reference_height", std::nullopt, "m above the ground");
  dp.sample_interval = tr.positive("sample_interval", 0.01, "s");
  dp.direction = tr.vec3("direction", Vector3d::UnitX(), "1, the mean-wind direction, global");
  if (Vector3d(dp.direction.x(), 0.0, dp.direction.z()).norm() == 0.0)
    tr.fail("direction", "a direction with a horizontal part", "a vertical or zero vector");
  const double seed = tr.nonNegative("seed", 0.0, "an integer, the turbulence's random stream");
  if (seed != std::floor(seed) || seed > 9.0e15) tr.fail("seed", "an integer >= 0 (below 9e15)", num(seed));
  dp.seed = static_cast<std::uint64_t>(seed);
  dp.duration = end_time;
  if (dp.duration / dp.sample_interval > 1e7)
    tr.fail("sample_interval", "at most 1e7 samples over end_time", num(dp.duration / dp.sample_interval) + " samples");
  wind.turbulence.emplace(dp);
}

// [environment.wind]
void readWind(const Reader& r, const std::string& file, double end_time, WindField& wind) {
  const toml::table* wt = r.table("wind", "a table { constant = [..], profile = [[height, vx, vz], ..] }");
  if (!wt) return;
  Reader w(file, *wt, "environment.wind", kWindKeys);
  wind.constant = w.vec3("constant", Vector3d::Zero(), "m/s, global");
  readWindProfile(w, wind);
  if (const toml::table* st = w.table("shear", "a table { wind_at_reference = [..], reference_height = .., exponent = .. }")) {
    Reader sr(file, *st, "environment.wind.shear", kShearKeys);
    wind.shear.emplace(sr.vec3("wind_at_reference", std::nullopt, "m/s, global"),
                       sr.positive("reference_height", std::nullopt, "m above the ground"),
                       sr.nonNegative("exponent", std::nullopt, "1, the power-law exponent"));
  }
  const auto gusts = w.tables("gust");
  for (std::size_t i = 0; i < gusts.size(); ++i) {
    Reader gr(file, *gusts[i], "environment.wind.gust[" + std::to_string(i) + "]", kGustKeys);
    wind.gusts.emplace_back(gr.number("start", std::nullopt, "the gust's start time [s]"),
                            gr.positive("duration", std::nullopt, "s"),
                            gr.vec3("amplitude", std::nullopt, "m/s, global, the peak"));
  }
  readTurbulence(w, file, end_time, wind);
}

// [environment]: gravity, atmosphere, wind.
void readEnvironment(const Reader& top, const std::string& file, double end_time, Model& m) {
  const toml::table* t = top.table("environment", "a table [environment]");
  if (!t) return;
  Reader r(file, *t, "environment", kEnvironmentKeys);
  m.gravity = r.vec3("gravity", m.gravity, "m/s^2, global");
  m.gravity_model.uniform = m.gravity;
  if (r.choice("gravity_model", "uniform", {"uniform", "inverse_square"}) == "inverse_square") {
    m.gravity_model.kind = GravityModel::Kind::InverseSquare;
    if (r.has("gravity")) r.fail("gravity", "no uniform gravity vector with gravity_model = \"inverse_square\"", "both");
  } else {
    for (const char* key : {"gravitational_parameter", "planet_radius"})
      if (r.has(key))
        r.fail(key, std::string(key) + " only with gravity_model = \"inverse_square\"",
               std::string(key) + " with uniform gravity");
  }
  m.gravity_model.mu = r.positive("gravitational_parameter", m.gravity_model.mu, "m^3/s^2");
  m.gravity_model.radius = r.positive("planet_radius", m.gravity_model.radius, "m");
  const std::string atm = r.choice("atmosphere", "us1976", {"us1976", "mars", "constant"});
  m.atmosphere.kind = atm == "mars"       ? Atmosphere::Kind::Mars
                      : atm == "constant" ? Atmosphere::Kind::Constant
                                          : Atmosphere::Kind::Us1976;
  if (m.atmosphere.kind == Atmosphere::Kind::Constant) {
    m.atmosphere.constant.density = r.nonNegative("density", m.atmosphere.constant.density, "kg/m^3");
  } else if (r.has("density")) {
    r.fail("density", "density only with atmosphere = \"constant\"", "density with atmosphere = " + inQuotes(atm));
  }
  m.atmosphere.ground_altitude = r.number("ground_altitude", 0.0, "a number [m above the atmosphere's datum]");
  try {
    (void)m.atmosphere.at(m.atmosphere.ground_altitude);
  } catch (const std::out_of_range& e) {
    r.fail("ground_altitude", "an altitude inside the atmosphere model",
           num(m.atmosphere.ground_altitude) + " (" + e.what() + ")");
  }
  readWind(r, file, end_time, m.wind);
}

// One [[virtual_body]] as read, before the tree is sorted.
struct VirtualBodyIn {
  VirtualBody vb;
  std::string parent;
  VirtualBodyInitial init;
  std::string path;  // "virtual_body[k]"
  const toml::table* table = nullptr;
};

// virtual_body.lock: component names of the VGC type.
void readLock(const Reader& r, VirtualBody& vb) {
  const toml::node* ln = r.node("lock");
  if (!ln) return;
  const auto& comps = vgcComponentNames(vb.type);
  const std::vector<std::string> compv(comps.begin(), comps.end());
  const std::string article = vb.type == VgcType::Euler ? "an " : "a ";
  const std::string expected = "component names of " + article + vgcTypeName(vb.type) + " VGC (" + join(compv, ", ", true) + ")";
  const toml::array* a = ln->as_array();
  if (!a) r.fail("lock", "an array of " + expected, describe(*ln));
  for (std::size_t j = 0; j < a->size(); ++j) {
    const toml::node& e = *a->get(j);
    const auto s = e.value<std::string>();
    const auto it = s ? std::find(compv.begin(), compv.end(), *s) : compv.end();
    if (it == compv.end())
      r.failAt(e.source(), r.full("lock") + "[" + std::to_string(j) + "]", "one of the " + expected,
               describe(e) + (s ? didYouMean(*s, compv) : ""));
    if (vb.locked[static_cast<std::size_t>(it - compv.begin())])
      r.failAt(e.source(), r.full("lock") + "[" + std::to_string(j) + "]", "each component at most once",
               inQuotes(*s) + " again");
    vb.locked[static_cast<std::size_t>(it - compv.begin())] = true;
  }
}

// virtual_body.q and qdot, in deg for the angles.
void readCoordinates(const Reader& r, VirtualBodyIn& v) {
  if (!r.has("q")) {
    if (r.has("qdot")) r.fail("qdot", "qdot only together with q (the initial coordinates)", "qdot without q");
    return;
  }
  const auto& comps = vgcComponentNames(v.vb.type);
  v.init.given = true;
  Vector3d scale;
  std::string unit;
  for (int j = 0; j < 3; ++j) {
    const bool ang = vgcComponentIsAngle(v.vb.type, j);
    scale[j] = ang ? kDeg : 1.0;
    unit += std::string(j ? ", " : "") + comps[static_cast<std::size_t>(j)] + (ang ? " deg" : " m");
  }
  v.init.q = r.vec3("q", std::nullopt, unit).cwiseProduct(scale);
  v.init.qd = r.vec3("qdot", Vector3d::Zero(), unit + ", per s").cwiseProduct(scale);
  if (v.vb.type == VgcType::Cable && !(v.init.q[1] > 0.0))
    r.failAt(r.elementRegion("q", 1), r.full("q") + "[1]", "a cable length d > 0 [m]", num(v.init.q[1]));
}

VirtualBodyIn readVirtualBody(const std::string& file, const toml::table& t, std::string path) {
  VirtualBodyIn v;
  v.path = std::move(path);
  v.table = &t;
  Reader r(file, t, v.path, kVirtualBodyKeys);
  v.vb.name = r.name();
  if (v.vb.name == "ground") r.fail("name", "a name other than \"ground\" (the global frame)", "\"ground\"");
  v.parent = r.string("parent", "ground", "the name of a virtual body, or \"ground\"");
  const std::string type = r.choice("type", std::nullopt, {"cable", "euler", "cartesian"});
  v.vb.type = type == "cable" ? VgcType::Cable : type == "euler" ? VgcType::Euler : VgcType::Cartesian;
  v.vb.attach = r.vec3("attach", Vector3d::Zero(), "m, in the parent's frame");
  v.vb.mount =
      rotationFromEulerVgc(r.vec3("mount_deg", Vector3d::Zero(), "deg: roll about X, yaw about Y, pitch about Z") * kDeg);
  readLock(r, v.vb);
  readCoordinates(r, v);
  return v;
}

// The file indices of the virtual bodies, parent before child; fails at a cycle or an unknown parent.
std::vector<int> sortParentFirst(const std::string& file, const std::vector<VirtualBodyIn>& vin,
                                 const std::map<std::string, int>& vindex) {
  std::vector<int> order, visit_state(vin.size(), 0);  // 0 new, 1 on the current chain, 2 done
  std::function<void(int, std::vector<int>&)> visit = [&](int k, std::vector<int>& chain) {
    if (visit_state[k] == 2) return;
    const Reader r(file, *vin[k].table, vin[k].path, kVirtualBodyKeys);
    if (visit_state[k] == 1) {
      std::string cyc;
      for (auto it = std::find(chain.begin(), chain.end(), k); it != chain.end(); ++it)
        cyc += inQuotes(vin[*it].vb.name) + " -> ";
      r.fail("parent", "a tree (every chain of parents ends at \"ground\")", "a cycle " + cyc + inQuotes(vin[k].vb.name));
    }
    visit_state[k] = 1;
    chain.push_back(k);
    if (vin[k].parent != "ground") {
      auto p = vindex.find(vin[k].parent);
      if (p == vindex.end()) {
        std::vector<std::string> known{"ground"};
        for (const auto& kv : vindex) known.push_back(kv.first);
        r.fail("parent", "\"ground\" or the name of a [[virtual_body]] (" + join(known, ", ", true) + ")",
               inQuotes(vin[k].parent) + didYouMean(vin[k].parent, known));
      }
      visit(p->second, chain);
    }
    chain.pop_back();
    visit_state[k] = 2;
    order.push_back(k);
  };
  for (int k = 0; k < static_cast<int>(vin.size()); ++k) {
    std::vector<int> chain;
    visit(k, chain);
  }
  return order;
}

// [[virtual_body]]: read, then sorted parent before child into m.vbodies and out.initial.vbodies.
// Returns the Readers of the sorted virtual bodies.
std::vector<Reader> readVirtualBodies(const Reader& top, const std::string& file, LoadedModel& out) {
  std::vector<VirtualBodyIn> vin;
  std::map<std::string, int> vindex;  // name → file index
  const auto vtables = top.tables("virtual_body");
  if (vtables.empty()) top.missing("virtual_body", "at least one [[virtual_body]]");
  for (std::size_t k = 0; k < vtables.size(); ++k) {
    VirtualBodyIn v = readVirtualBody(file, *vtables[k], top.full("virtual_body") + "[" + std::to_string(k) + "]");
    if (vindex.count(v.vb.name))
      Reader(file, *vtables[k], v.path, kVirtualBodyKeys)
          .fail("name", "a name no other virtual body has",
                inQuotes(v.vb.name) + ", already virtual_body[" + std::to_string(vindex[v.vb.name]) + "]");
    vindex[v.vb.name] = static_cast<int>(k);
    vin.push_back(std::move(v));
  }
  Model& m = out.model;
  std::vector<Reader> readers;
  for (int k : sortParentFirst(file, vin, vindex)) {
    VirtualBody vb = vin[k].vb;
    vb.parent = vin[k].parent == "ground" ? -1 : m.findVirtualBody(vin[k].parent);
    m.vbodies.push_back(vb);
    out.initial.vbodies.push_back(vin[k].init);
    readers.emplace_back(file, *vin[k].table, vin[k].path, kVirtualBodyKeys);
  }
  return readers;
}

// A [[body]]'s initial state: position, velocity, attitude_deg, body_rate_deg.
BodyInitial readBodyInitial(const Reader& r, VgcType vtype, const std::string& vb, const Vector3d& default_velocity) {
  BodyInitial bi;
  if (r.has("position")) {
    bi.given = true;
    bi.position = r.vec3("position", std::nullopt, "m, global");
    bi.velocity = r.vec3("velocity", default_velocity, "m/s, global");
  }
  for (const char* key : {"velocity", "attitude_deg", "body_rate_deg"})
    if (r.has(key) && !bi.given)
      r.fail(key, std::string(key) + " only together with position", std::string(key) + " without position");
  if (vtype == VgcType::Cable)
    for (const char* key : {"attitude_deg", "body_rate_deg"})
      if (r.has(key))
        r.fail(key, "no " + std::string(key) + " on a body riding a cable VGC (its attitude and rate follow from the line)",
               std::string(key) + " on a body of cable virtual body " + inQuotes(vb));
  if (vtype == VgcType::Cartesian && r.has("body_rate_deg"))
    r.fail("body_rate_deg", "no body_rate_deg on a body riding a cartesian VGC (it only translates: its rate is its parent's)",
           "body_rate_deg on a body of cartesian virtual body " + inQuotes(vb));
  if (r.has("attitude_deg")) {
    bi.has_attitude = true;
    bi.attitude =
        rotationFromEulerVgc(r.vec3("attitude_deg", std::nullopt, "deg: roll about X, yaw about Y, pitch about Z") * kDeg);
  }
  if (r.has("body_rate_deg")) {
    bi.has_rate = true;
    bi.body_rate = r.vec3("body_rate_deg", std::nullopt, "deg/s, body axes") * kDeg;
  }
  return bi;
}

// body.shape (for `ppsim view` only): { box = [a, b, c] } edge lengths along the body axes, or { sphere = r }.
BodyShape readBodyShape(const std::string& file, const Reader& r) {
  BodyShape s;
  if (!r.has("shape")) return s;
  const std::string expected = "a table { box = [a, b, c] } (m, edge lengths along the body axes) or { sphere = r } (m)";
  Reader e(file, *r.table("shape", expected), r.full("shape"), kBodyShapeKeys);
  if (e.has("box") == e.has("sphere")) e.failTable(expected, e.has("box") ? "both box and sphere" : "neither box nor sphere");
  if (e.has("box")) {
    s.kind = BodyShapeKind::Box;
    s.size = e.vec3("box", std::nullopt, "m");
    if (!(s.size.minCoeff() > 0.0)) e.fail("box", "three edge lengths > 0 [m]", "an edge length <= 0");
  } else {
    s.kind = BodyShapeKind::Sphere;
    s.size.x() = e.positive("sphere", std::nullopt, "m, the radius");
  }
  return s;
}

// [[body]] k, with its drag or [body.aero], into m and out.initial.
void readBody(const Reader& r, const std::string& file, const Vector3d& default_velocity, LoadedModel& out) {
  Model& m = out.model;
  RealBody b;
  b.name = r.name();
  if (const int j = m.findBody(b.name); j >= 0)
    r.fail("name", "a name no other body has", inQuotes(b.name) + ", already body[" + std::to_string(j) + "]");
  const std::string vb = r.string("virtual_body", std::nullopt, "the name of a [[virtual_body]]");
  b.vbody = m.findVirtualBody(vb);
  if (b.vbody < 0) {
    std::vector<std::string> known;
    for (const VirtualBody& v : m.vbodies) known.push_back(v.name);
    std::sort(known.begin(), known.end());
    r.fail("virtual_body", "the name of a [[virtual_body]] (" + join(known, ", ", true) + ")",
           inQuotes(vb) + didYouMean(vb, known));
  }
  b.mass = r.positive("mass", std::nullopt, "kg");
  b.com = r.vec3("com", Vector3d::Zero(), "m, in the virtual body's frame");
  b.inertia = readSymmetric(r, "inertia", "kg m^2", MatrixRule::PositiveDefiniteInertia);
  b.added_mass = readSymmetric(r, "added_mass", "kg", MatrixRule::SemiDefinite);
  b.added_inertia = readSymmetric(r, "added_inertia", "kg m^2", MatrixRule::SemiDefinite);
  if (r.has("appears_at")) b.appears_at = r.name("appears_at");
  b.appear_offset = r.vec3("appear_offset", Vector3d::Zero(), "m, global, from the body it appears at");
  if (r.has("appear_offset") && b.appears_at.empty())
    r.fail("appear_offset", "appear_offset only with appears_at", "no appears_at");
  b.shape = readBodyShape(file, r);
  readBodyAero(file, r, b, m);  // [body.aero]; it excludes drag_area and center_of_pressure
  if (r.has("drag_area") || r.has("center_of_pressure")) {
    BodyDrag d;
    d.name = b.name;
    d.vbody = b.vbody;
    d.drag_area = r.nonNegative("drag_area", std::nullopt, "m^2, C_D times reference area");
    d.point = b.com + r.vec3("center_of_pressure", Vector3d::Zero(), "m, from the body's CoM, body axes");
    m.drags.push_back(d);
  }
  out.initial.bodies.push_back(readBodyInitial(r, m.vbodies[b.vbody].type, vb, default_velocity));
  m.bodies.push_back(b);
}

// The [[body]] names and indices, for the sections that name bodies.
std::map<std::string, int> bodyIndex(const Model& m) {
  std::map<std::string, int> out;
  for (std::size_t k = 0; k < m.bodies.size(); ++k) out[m.bodies[k].name] = static_cast<int>(k);
  return out;
}

// An endpoint: { body = "name", point = [..] } (point from the body's CoM, body axes) or { ground = [..] }.
Endpoint readEndpoint(const Reader& r, const std::string& file, const std::string& key, const Model& m) {
  const std::string expected = "a table { body = \"name\", point = [x, y, z] } or { ground = [x, y, z] }";
  const toml::table* t = r.table(key, expected);
  if (!t) r.missing(key, expected);
  Reader e(file, *t, r.full(key), kEndpointKeys);
  Endpoint ep;
  if (e.has("ground")) {
    if (e.has("body")) e.fail("body", "either body or ground, not both", "both");
    if (e.has("point")) e.fail("point", "no point with ground (ground = [x, y, z] is the point)", "both");
    ep.vbody = -1;
    ep.point = e.vec3("ground", std::nullopt, "m, global");
    return ep;
  }
  const auto known = namesOf(bodyIndex(m));
  const std::string expected_body = "the name of a [[body]] (" + join(known, ", ", true) + ")";
  if (!e.has("body")) e.missing("body", expected_body + ", or ground = [x, y, z]");
  const std::string bn = e.string("body", std::nullopt, expected_body);
  const int b = m.findBody(bn);
  if (b < 0) e.fail("body", expected_body, inQuotes(bn) + didYouMean(bn, known));
  ep.vbody = m.bodies[b].vbody;
  ep.point = m.bodies[b].com + e.vec3("point", Vector3d::Zero(), "m, from the body's CoM, body axes");
  return ep;
}

// [[line]] k: its elasticity, and either along (a cable VGC, Eq. 18; finalize checks it) or from/to.
Line readLine(const Reader& r, const std::string& file, const Model& m, const std::vector<Line>& lines) {
  Line l;
  l.name = r.name();
  for (std::size_t j = 0; j < lines.size(); ++j)
    if (lines[j].name == l.name)
      r.fail("name", "a name no other line has", inQuotes(l.name) + ", already line[" + std::to_string(j) + "]");
  l.damping = r.nonNegative("damping", 0.0, "N s/m");
  l.length = r.nonNegative("length", std::nullopt, "m");
  l.tension_only = r.boolean("tension_only", true);
  readLineElasticity(file, r, l);
  if (!r.has("along")) {
    l.a = readEndpoint(r, file, "from", m);
    l.b = readEndpoint(r, file, "to", m);
    if (l.a.vbody == -1 && l.b.vbody == -1) r.fail("to", "at least one end on a body", "both ends on the ground");
    return l;
  }
  if (r.has("from") || r.has("to")) r.fail("along", "either along or from/to, not both", "both");
  const std::string vb = r.string("along", std::nullopt, "the name of a cable [[virtual_body]]");
  l.cable_vbody = m.findVirtualBody(vb);
  if (l.cable_vbody < 0) {
    std::vector<std::string> cables;
    for (const auto& vbd : m.vbodies)
      if (vbd.type == VgcType::Cable) cables.push_back(vbd.name);
    r.fail("along", "the name of a virtual body of type \"cable\" (" + join(cables, ", ", true) + ")",
           inQuotes(vb) + ", which is not a virtual body" + didYouMean(vb, cables));
  }
  return l;
}

// [[load]] k.
AppliedLoad readLoad(const Reader& r, const Model& m) {
  AppliedLoad ld;
  ld.name = r.name();
  for (std::size_t j = 0; j < m.loads.size(); ++j)
    if (m.loads[j].name == ld.name)
      r.fail("name", "a name no other load has", inQuotes(ld.name) + ", already load[" + std::to_string(j) + "]");
  const std::string bn = r.string("body", std::nullopt, "the name of a [[body]]");
  const int b = m.findBody(bn);
  if (b < 0) {
    const auto known = namesOf(bodyIndex(m));
    r.fail("body", "the name of a [[body]] (" + join(known, ", ", true) + ")", inQuotes(bn) + didYouMean(bn, known));
  }
  ld.vbody = m.bodies[b].vbody;
  ld.point = m.bodies[b].com + r.vec3("point", Vector3d::Zero(), "m, from the body's CoM, body axes");
  ld.force = r.vec3("force", Vector3d::Zero(), "N");
  ld.torque = r.vec3("torque", Vector3d::Zero(), "N m");
  ld.body_frame = r.choice("frame", "global", {"global", "body"}) == "body";
  return ld;
}

// [[body]], [[line]] and [[load]].
void readBodiesLinesLoads(const Reader& top, const std::string& file, const Vector3d& default_velocity, LoadedModel& out) {
  const auto btables = top.tables("body");
  for (std::size_t k = 0; k < btables.size(); ++k)
    readBody(Reader(file, *btables[k], top.full("body") + "[" + std::to_string(k) + "]", kBodyKeys), file, default_velocity, out);
  Model& m = out.model;
  const auto ltables = top.tables("line");
  for (std::size_t k = 0; k < ltables.size(); ++k)
    m.lines.push_back(
        readLine(Reader(file, *ltables[k], top.full("line") + "[" + std::to_string(k) + "]", kLineKeys), file, m, m.lines));
  const auto dtables = top.tables("load");
  for (std::size_t k = 0; k < dtables.size(); ++k)
    m.loads.push_back(readLoad(Reader(file, *dtables[k], top.full("load") + "[" + std::to_string(k) + "]", kLoadKeys), m));
}

// A free coordinate with no mass beyond it has no inertia: λ would be singular.
void checkMassBeyondFreeCoordinates(const Model& m, const std::vector<Reader>& vbody_readers) {
  const int n = m.numVirtualBodies();
  std::vector<bool> carries(n, false);
  for (const RealBody& b : m.bodies) carries[b.vbody] = true;
  for (int i = n - 1; i >= 0; --i)
    if (carries[i] && m.vbodies[i].parent >= 0) carries[m.vbodies[i].parent] = true;
  for (int i = 0; i < n; ++i) {
    const auto& lk = m.vbodies[i].locked;
    if (!carries[i] && !(lk[0] && lk[1] && lk[2]))
      vbody_readers[i].failTable("a virtual body that carries mass (a [[body]] on it or on a virtual body beneath it)",
                                 "none on " + inQuotes(m.vbodies[i].name) + " or beneath it");
  }
}

// The initial state away from the coordinate singularities (the rule of the runtime check,
// findCoordinateSingularity), located at q or, if the state came from the bodies, at mount_deg.
void checkInitialSingularity(const Model& m, const State& st, const std::vector<Reader>& vbody_readers) {
  const auto s = findCoordinateSingularity(m, st.q);
  if (!s) return;
  const VirtualBody& vb = m.vbodies[s->vbody];
  const Reader& r = vbody_readers[s->vbody];
  const std::string comp = vgcComponentNames(vb.type)[static_cast<std::size_t>(s->component)];
  const std::string expected = "an initial state away from the " + std::string(vgcTypeName(vb.type)) +
                               " VGC's coordinate singularity (|cos " + comp + "| >= " + num(kSingularCos) +
                               "; aim mount_deg away from it)";
  const std::string found = comp + " = " + num(st.q[3 * s->vbody + s->component] / kDeg) + " deg";
  if (r.has("q"))
    r.failAt(r.elementRegion("q", static_cast<std::size_t>(s->component)), r.full("q") + "[" + std::to_string(s->component) + "]",
             expected, found);
  r.fail("mount_deg", expected, found);
}

}  // namespace

LoadedModel loadModelTable(const toml::table& root, const std::string& text, const std::string& name) {
  const Reader top(name, root, "", kTopKeys);
  if (top.has("stage"))
    top.fail("stage", "no [[stage]] in a single-stage model (load it with loadStagedModelFile: ppsim run does)",
             "[[stage]] tables");
  return loadModelParts(top, top, text, name);
}

LoadedModel loadModelParts(const Reader& shared, const Reader& top, const std::string& text, const std::string& name) {
  LoadedModel out;
  out.path = name;
  out.text = text;
  const std::string& file = name;
  readSimulation(shared, file, out.settings);
  Model& m = out.model;
  readEnvironment(shared, file, out.settings.end_time, m);
  Vector3d default_velocity = Vector3d::Zero();
  if (const toml::table* t = shared.table("initial", "a table [initial]"))
    default_velocity = Reader(file, *t, "initial", kInitialKeys).vec3("velocity", default_velocity, "m/s, global");
  const std::vector<Reader> vbody_readers = readVirtualBodies(top, file, out);
  readBodiesLinesLoads(top, file, default_velocity, out);
  const std::map<std::string, int> bindex = bodyIndex(m);
  readContacts(file, top, bindex, m);
  readParachutes(top, file, m, bindex);
  readEvents(top, file, m);
  checkMassBeyondFreeCoordinates(m, vbody_readers);
  try {
    m.finalize();
    out.initial_state = makeInitialState(m, out.initial);
  } catch (const ModelError& e) {
    throwLocated(e, top, file);
  }
  checkInitialSingularity(m, out.initial_state, vbody_readers);
  // [[deployment]]: after the initial state (its default start_length is the cable's initial d).
  readDeployments(top, file, out);
  return out;
}

LoadedModel loadModelFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": expected a readable TOML file, found none (cannot open it)");
  std::stringstream ss;
  ss << in.rdbuf();
  return loadModelString(ss.str(), path);
}

}  // namespace ppsim
