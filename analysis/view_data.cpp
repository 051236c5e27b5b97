#include "analysis/view_data.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <stdexcept>

#include "core/config/config.hpp"
#include "core/deployment.hpp"
#include "core/errors.hpp"
#include "core/stages.hpp"
#include "montecarlo/io/h5.hpp"
#include "montecarlo/io/study_layout.hpp"
#include "montecarlo/study.hpp"

namespace ppsim::analysis {

namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr std::uint8_t kUnknownCode = 255;
// A point mass (a fitting) or a deployment bag is drawn as a sphere of this density: r = (3 m / (4 π ρ))^(1/3).
constexpr double kPointMassDensity = 500.0;  // [kg/m^3]
constexpr double kPi = 3.14159265358979323846;

std::string expectedFile(const std::string& path) {
  return path + ": expected a ppsim run file (ppsim run --out) or a study file (ppsim mc), found ";
}

// The kept runs of a study: the groups /trajectories/<run> that hold a trajectory (a time vector).
std::vector<std::size_t> keptRuns(hid_t f) {
  std::vector<std::size_t> out;
  if (!h5::exists(f, layout::kTrajectories)) return out;
  for (const std::string& r : h5::listGroup(f, layout::kTrajectories)) {
    if (r.empty() || r.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::size_t i = std::stoul(r);
    if (h5::exists(f, layout::trajectoryGroup(i) + "/" + layout::kTrajectoryTime)) out.push_back(i);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The uniform box of a body's inertia and mass: edge a_x = sqrt(6 (I_y + I_z − I_x) / m) along each principal axis.
void setBoxFromInertia(const RealBody& b, ViewBody& v) {
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(b.inertia);
  Matrix3d axes = es.eigenvectors();
  if (axes.determinant() < 0) axes.col(2) *= -1.0;
  const Vector3d I = es.eigenvalues();
  for (int k = 0; k < 3; ++k) v.size[k] = std::sqrt(std::max(0.0, 6.0 * (I[(k + 1) % 3] + I[(k + 2) % 3] - I[k]) / b.mass));
  v.box_axes = Eigen::Quaterniond(axes);
}

ViewBody makeViewBody(const RealBody& b, const std::string& canopy_of, bool bag) {
  ViewBody v;
  v.name = b.name;
  v.mass = b.mass;
  if (b.shape.kind == BodyShapeKind::Box) {
    v.shape = ViewShape::Box;
    v.size = b.shape.size;
    v.shape_source = "body.shape";
  } else if (b.shape.kind == BodyShapeKind::Sphere) {
    v.shape = ViewShape::Sphere;
    v.size.x() = b.shape.size.x();
    v.shape_source = "body.shape";
  } else if (!canopy_of.empty()) {
    v.shape = ViewShape::Canopy;
    v.shape_source = "parachute " + canopy_of;
  } else if (b.inertia.trace() > 0.0 && !bag) {
    v.shape = ViewShape::Box;
    setBoxFromInertia(b, v);
    v.shape_source = "inertia";
  } else {
    v.shape = ViewShape::Sphere;
    v.size.x() = std::cbrt(3.0 * b.mass / (4.0 * kPi * kPointMassDensity));
    v.shape_source = bag ? "deployment bag" : "point mass";
  }
  return v;
}

// The stages' order in this run: stage 0 from t0, then each stage its fired next_stage event switched to.
struct StageSpan {
  std::size_t stage = 0;
  double from = 0.0, to = std::numeric_limits<double>::infinity();
};

std::vector<StageSpan> findStageSpans(const StagedModel& sm, const std::map<std::string, double>& fired, double t0) {
  std::vector<StageSpan> spans{{0, t0}};
  for (std::size_t guard = 0; guard <= sm.stages.size(); ++guard) {
    const Model& m = sm.stages[spans.back().stage].model;
    const Event* next = nullptr;
    double when = std::numeric_limits<double>::infinity();
    for (const Event& e : m.events) {
      const auto it = fired.find(e.name);
      if (!e.next_stage.empty() && it != fired.end() && it->second >= spans.back().from && it->second < when)
        next = &e, when = it->second;
    }
    if (!next) break;
    const auto k = std::find(sm.names.begin(), sm.names.end(), next->next_stage);
    if (k == sm.names.end()) break;
    spans.back().to = when;
    spans.push_back({static_cast<std::size_t>(k - sm.names.begin()), when});
  }
  return spans;
}

// A line end of stage model `m` as a point of a view body: a model endpoint is a point of a virtual body;
// the real body riding it gives that frame (p_end = p_CoM + R (point − com)).
ViewEnd makeViewEnd(const Model& m, const Endpoint& e, const std::vector<ViewBody>& bodies, const std::string& line,
                    std::vector<std::string>& notes) {
  ViewEnd out;
  if (e.vbody < 0) {
    out.point = e.point;
    return out;
  }
  const auto index = [&](int body) {
    const std::string& name = m.bodies[static_cast<std::size_t>(body)].name;
    for (std::size_t k = 0; k < bodies.size(); ++k)
      if (bodies[k].name == name) return static_cast<int>(k);
    return -1;
  };
  const std::vector<int>& on = m.bodies_on[static_cast<std::size_t>(e.vbody)];
  if (!on.empty()) {
    out.body = index(on.front());
    out.point = e.point - m.bodies[static_cast<std::size_t>(on.front())].com;
    return out;
  }
  // No body rides it: the first body on a virtual body below it (its CoM), noted.
  for (std::size_t b = 0; b < m.bodies.size(); ++b) {
    const std::vector<int>& anc = m.ancestors[static_cast<std::size_t>(m.bodies[b].vbody)];
    if (std::find(anc.begin(), anc.end(), e.vbody) != anc.end()) {
      out.body = index(static_cast<int>(b));
      notes.push_back("line " + line + ": an end on virtual body " + m.vbodies[static_cast<std::size_t>(e.vbody)].name +
                      ", which carries no body, is drawn at the CoM of " + m.bodies[b].name);
      return out;
    }
  }
  return out;
}

std::vector<float> toFloats(const std::vector<double>& v) { return {v.begin(), v.end()}; }

std::vector<std::uint8_t> toCodes(const std::vector<double>& v) {
  std::vector<std::uint8_t> out(v.size(), kUnknownCode);
  for (std::size_t i = 0; i < v.size(); ++i)
    if (std::isfinite(v[i]) && v[i] >= 0.0 && v[i] < kUnknownCode) out[i] = static_cast<std::uint8_t>(v[i]);
  return out;
}

// A signal of the trajectory group: [N·comps] values, or empty when absent; a wrong shape is a damaged file.
std::vector<double> readSignal(hid_t g, const std::string& path, std::size_t n, std::size_t comps, const std::string& where) {
  if (!h5::exists(g, path)) return {};
  std::vector<hsize_t> dims;
  std::vector<double> v = h5::readDoubles(g, path, &dims);
  if (v.size() != n * comps)
    throw ConfigError(where + ": expected " + path + " of " + std::to_string(n) + " × " + std::to_string(comps) +
                      " values (one row per sample of t), found " + std::to_string(v.size()));
  return v;
}

}  // namespace

const char* viewShapeName(ViewShape s) {
  switch (s) {
    case ViewShape::Box:
      return "box";
    case ViewShape::Sphere:
      return "sphere";
    case ViewShape::Canopy:
      return "canopy";
  }
  return "sphere";
}

std::string describeRuns(const std::vector<std::size_t>& runs) {
  std::string out;
  for (std::size_t i = 0; i < runs.size();) {
    std::size_t j = i;
    while (j + 1 < runs.size() && runs[j + 1] == runs[j] + 1) ++j;
    if (!out.empty()) out += ", ";
    out += std::to_string(runs[i]);
    if (j > i) out += (j == i + 1 ? ", " : "-") + std::to_string(runs[j]);
    i = j + 1;
  }
  return out;
}

ViewData readViewData(const std::string& path, std::optional<std::size_t> run) {
  using namespace layout;
  h5::silenceDiagnostics();
  ViewData v;
  v.source = path;
  h5::Handle file;
  H5E_BEGIN_TRY { file = h5::Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose); }
  H5E_END_TRY;
  if (file.id() < 0) throw ConfigError(expectedFile(path) + "a file HDF5 cannot open");
  const hid_t f = file.id();
  if (!h5::exists(f, kMeta)) throw ConfigError(expectedFile(path) + "an HDF5 file without /meta");
  h5::Handle meta = h5::openGroup(f, kMeta);
  const bool study = h5::hasAttribute(meta.id(), kMetaKind) && h5::readStringAttribute(meta.id(), kMetaKind) == kStudyKind;
  if (!h5::hasAttribute(meta.id(), kMetaConfigText))
    throw ConfigError(expectedFile(path) + "an HDF5 file whose /meta has no config_text");
  const std::string config_text = h5::readStringAttribute(meta.id(), kMetaConfigText);
  v.config_path = h5::hasAttribute(meta.id(), kMetaConfigPath) ? h5::readStringAttribute(meta.id(), kMetaConfigPath) : "";
  StagedModel sm;
  if (study) {
    meta = h5::Handle();
    file = openStudy(path, StudyAccess::ReadOnly, " or a run file (ppsim run --out)");
    h5::Handle m = h5::openGroup(file.id(), kMeta);
    v.kind = "study";
    const std::vector<std::uint8_t> codes = h5::readU8(file.id(), kStatusCode);
    const std::vector<std::size_t> kept = keptRuns(file.id());
    const std::string keptText = kept.empty() ? "none (the study was made with --keep-trajectories none)"
                                              : "run" + std::string(kept.size() > 1 ? "s " : " ") + describeRuns(kept);
    v.run = run.value_or(0);
    if (v.run >= codes.size())
      throw ConfigError("--run " + std::to_string(v.run) + ": expected a run of the study " + path + " (0 … " +
                        std::to_string(codes.size() - 1) + ") with a kept trajectory; kept: " + keptText);
    if (std::find(kept.begin(), kept.end(), v.run) == kept.end())
      throw ConfigError("--run " + std::to_string(v.run) + ": the study " + path + " kept no trajectory of run " +
                        std::to_string(v.run) +
                        (codes[v.run] == static_cast<std::uint8_t>(RunCode::NotRun) ? " (not run yet)" : "") +
                        "; kept: " + keptText + " (ppsim mc --keep-trajectories chooses them)");
    const std::vector<std::string> reasons = h5::readStrings(file.id(), kStatusReason);
    v.status = codes[v.run] == static_cast<std::uint8_t>(RunCode::Ok) ? "ok" : "failed: " + reasons.at(v.run);
    // The run's own model: the config with the run's sampled values (as the study ran it).
    const StudyDefinition def = makeStudyFromStrings(
        config_text, v.config_path, h5::readStringAttribute(m.id(), kMetaDispersionText),
        h5::readStringAttribute(m.id(), kMetaDispersionPath), h5::readU64Attribute(m.id(), kMetaSeed), codes.size());
    std::vector<hsize_t> dims;
    const std::vector<double> values = h5::readDoubles(file.id(), kInputValues, &dims);
    const std::size_t P = dims.size() > 1 ? dims[1] : 0;
    sm = makeRunModel(def,
                      std::vector<double>(values.begin() + static_cast<std::ptrdiff_t>(v.run * P),
                                          values.begin() + static_cast<std::ptrdiff_t>((v.run + 1) * P)),
                      v.run);
  } else {
    if (!h5::exists(f, kRunStatus) || !h5::exists(f, trajectoryGroup(0) + "/" + kTrajectoryTime))
      throw ConfigError(expectedFile(path) + "an HDF5 file with neither /meta kind = \"" + std::string(kStudyKind) +
                        "\" nor a run's /status/status and /trajectories/0");
    v.kind = "run";
    if (run && *run != 0)
      throw ConfigError("--run " + std::to_string(*run) + ": " + path + " is the output of ppsim run, which holds run 0 only");
    v.status = h5::readStrings(f, kRunStatus).at(0);
    sm = loadStagedModelString(config_text, v.config_path.empty() ? path + ":/meta/config_text" : v.config_path);
  }
  const hid_t fid = file.id();
  const std::string group = trajectoryGroup(v.run);
  const std::string where = path + ":/" + group;
  h5::Handle g = h5::openGroup(fid, group);
  v.t = h5::readDoubles(g.id(), kTrajectoryTime);
  const std::size_t N = v.t.size();
  if (N == 0) throw ConfigError(where + ": expected a trajectory of at least one sample, found none");
  v.ground_altitude = sm.stages.front().model.atmosphere.ground_altitude;

  // Key times that fired.
  std::map<std::string, double> fired;
  {
    const std::vector<std::string> names = h5::readStrings(fid, kKeyTimeNames);
    std::vector<hsize_t> dims;
    const std::vector<double> kt = h5::readDoubles(fid, kKeyTimeTime, &dims);
    const std::size_t E = dims.size() > 1 ? dims[1] : 0;
    for (std::size_t e = 0; e < std::min(E, names.size()); ++e) {
      const double te = kt.at(v.run * E + e);
      if (std::isfinite(te)) {
        fired[names[e]] = te;
        v.events.push_back({names[e], te});
      }
    }
    std::stable_sort(v.events.begin(), v.events.end(), [](const ViewEvent& a, const ViewEvent& b) { return a.time < b.time; });
  }
  const std::vector<StageSpan> spans = findStageSpans(sm, fired, v.t.front());
  for (const StageSpan& s : spans) v.stages.push_back({sm.names.empty() ? "" : sm.names[s.stage], s.from});

  // Bodies: every body of every stage (the output view's order) that the file has.
  const LoadedModel view = makeOutputView(sm);
  std::map<std::string, std::string> canopy_of;  // body → its parachute, in any stage
  std::vector<std::string> bags;                 // the bags of deployments, in any stage: small spheres
  for (const LoadedModel& st : sm.stages) {
    for (const Parachute& p : st.model.parachutes)
      canopy_of.emplace(st.model.bodies[static_cast<std::size_t>(p.body)].name, p.name);
    for (const Deployment& d : st.model.deployments) bags.push_back(st.model.bodies[static_cast<std::size_t>(d.bag)].name);
  }
  for (const RealBody& b : view.model.bodies) {
    const std::string base = std::string(kBodies) + "/" + b.name + "/";
    std::vector<double> p = readSignal(g.id(), base + kBodyPosition, N, 3, where);
    std::vector<double> q = readSignal(g.id(), base + kBodyQuaternion, N, 4, where);
    if (p.empty() || q.empty()) continue;
    const auto c = canopy_of.find(b.name);
    const bool bag = std::find(bags.begin(), bags.end(), b.name) != bags.end();
    ViewBody vb = makeViewBody(b, c == canopy_of.end() ? "" : c->second, bag);
    vb.position = toFloats(p);
    vb.quaternion = toFloats(q);
    v.bodies.push_back(std::move(vb));
  }
  if (v.bodies.empty()) throw ConfigError(where + ": expected the bodies of the model, found none of them");
  const auto bodyIndex = [&](const std::string& name) {
    for (std::size_t k = 0; k < v.bodies.size(); ++k)
      if (v.bodies[k].name == name) return static_cast<int>(k);
    return -1;
  };
  // The camera follows the heaviest box (the payload), else the heaviest body.
  for (std::size_t k = 0; k < v.bodies.size(); ++k) {
    const ViewBody& a = v.bodies[k];
    const ViewBody& best = v.bodies[static_cast<std::size_t>(v.follow)];
    const bool abox = a.shape == ViewShape::Box, bbox = best.shape == ViewShape::Box;
    if ((abox && !bbox) || (abox == bbox && a.mass > best.mass)) v.follow = static_cast<int>(k);
  }

  // Lines: their ends in each stage that has them, when they are hidden, their tension.
  for (const Line& l : view.model.lines) {
    std::vector<double> tension = readSignal(g.id(), std::string(kLines) + "/" + l.name + "/" + kLineTension, N, 1, where);
    if (tension.empty()) continue;
    ViewLine vl;
    vl.name = l.name;
    vl.tension_only = l.tension_only;
    vl.tension = toFloats(tension);
    for (const StageSpan& s : spans) {
      const Model& m = sm.stages[s.stage].model;
      const int li = m.findLine(l.name);
      if (li < 0) continue;
      const Line& ml = m.lines[static_cast<std::size_t>(li)];
      vl.ends.push_back(
          {s.from, makeViewEnd(m, ml.a, v.bodies, l.name, v.notes), makeViewEnd(m, ml.b, v.bodies, l.name, v.notes)});
      for (const Event& e : m.events) {
        const auto it = fired.find(e.name);
        if (it == fired.end() || it->second < s.from || it->second > s.to) continue;
        if (std::find(e.cut_lines.begin(), e.cut_lines.end(), li) == e.cut_lines.end()) continue;
        // A break is for good (later stages start with the line cut); a scripted cut lasts to the stage's end.
        vl.hidden.push_back({it->second, e.trigger == TriggerKind::LineBreak ? std::numeric_limits<double>::infinity() : s.to});
      }
    }
    for (float x : vl.tension)
      if (std::isfinite(x)) v.max_tension = std::max(v.max_tension, static_cast<double>(x));
    v.lines.push_back(std::move(vl));
  }

  // Parachutes: the canopy's axis and full size from the model, its drag area from the file.
  for (const Parachute& p : view.model.parachutes) {
    const int body = bodyIndex(view.model.bodies[static_cast<std::size_t>(p.body)].name);
    if (body < 0) continue;
    ViewParachute vp;
    vp.name = p.name;
    vp.body = body;
    vp.axis = p.axis.normalized();
    vp.full_drag_area = p.drag_area;
    vp.diameter = p.projected_diameter > 0.0 ? p.projected_diameter
                  : p.nominal_diameter > 0.0 ? p.nominal_diameter
                                             : 2.0 * std::sqrt(p.drag_area / kPi);
    const std::string base = std::string(kParachutes) + "/" + p.name + "/";
    vp.drag_area = toFloats(readSignal(g.id(), base + kParachuteDragArea, N, 1, where));
    vp.reef_stage = toCodes(readSignal(g.id(), base + kParachuteReefStage, N, 1, where));
    vp.phase = toCodes(readSignal(g.id(), base + kParachutePhase, N, 1, where));
    if (vp.drag_area.empty())
      v.notes.push_back("parachute " + p.name + ": the file has no drag area (written by ppsim before 2026-12); drawn full");
    v.parachutes.push_back(std::move(vp));
  }

  // The followed body's velocity and the wind there (the model's wind field of the stage at each sample).
  {
    const ViewBody& fb = v.bodies[static_cast<std::size_t>(v.follow)];
    std::vector<double> vel = readSignal(g.id(), std::string(kBodies) + "/" + fb.name + "/" + kBodyVelocity, N, 3, where);
    v.follow_velocity = vel.empty() ? std::vector<float>(3 * N, kNaNf) : toFloats(vel);
    v.wind.assign(3 * N, kNaNf);
    std::size_t span = 0;
    for (std::size_t i = 0; i < N; ++i) {
      while (span + 1 < spans.size() && v.t[i] >= spans[span + 1].from) ++span;
      const Vector3d p(fb.position[3 * i], fb.position[3 * i + 1], fb.position[3 * i + 2]);
      if (!p.allFinite()) continue;
      Vector3d w;
      try {
        w = sm.stages[spans[span].stage].model.wind.at(p, v.t[i], p.y());
      } catch (const std::out_of_range&) {  // past the turbulence's series: its mean wind
        WindField mean = sm.stages[spans[span].stage].model.wind;
        mean.turbulence.reset();
        w = mean.at(p, v.t[i], p.y());
      }
      for (int c = 0; c < 3; ++c) v.wind[3 * i + static_cast<std::size_t>(c)] = static_cast<float>(w[c]);
    }
  }
  return v;
}

namespace {

// A small JSON writer: enough for the manifest (objects, arrays, strings, numbers; NaN and ±inf as null).
class Json {
 public:
  std::string out;
  void boolean(bool b) {
    sep();
    out += b ? "true" : "false";
  }
  void str(const std::string& s) {
    out += '"';
    for (char c : s) {
      const auto u = static_cast<unsigned char>(c);
      if (c == '"' || c == '\\') {
        out += '\\';
        out += c;
      } else if (c == '<') {
        out += "\\u003c";  // never "</script>" inside the page
      } else if (u < 0x20) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\u%04x", u);
        out += buf;
      } else {
        out += c;
      }
    }
    out += '"';
  }
  void num(double x) {
    if (!std::isfinite(x)) {
      out += "null";
      return;
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", x);
    out += buf;
  }
  void key(const std::string& k) {
    sep();
    str(k);
    out += ':';
    first_ = true;
  }
  void open(char c) {
    sep();
    out += c;
    first_ = true;
  }
  void close(char c) {
    out += c;
    first_ = false;
  }
  void sep() {
    if (!first_) out += ',';
    first_ = false;
  }
  void value(double x) {
    sep();
    num(x);
  }
  void value(const std::string& s) {
    sep();
    str(s);
  }
  void vec(const Vector3d& p) {
    open('[');
    for (int k = 0; k < 3; ++k) value(p[k]);
    close(']');
  }
  // "key": value, one call.
  void field(const std::string& k, double x) {
    key(k);
    value(x);
  }
  void field(const std::string& k, const std::string& x) {
    key(k);
    value(x);
  }
  void field(const std::string& k, const char* x) { field(k, std::string(x)); }
  void field(const std::string& k, const Vector3d& p) {
    key(k);
    vec(p);
  }
  void field(const std::string& k, bool b) {
    key(k);
    boolean(b);
  }

 private:
  bool first_ = true;
};

// Appends typed arrays to the blob, each aligned to 4 bytes, and describes each in the manifest.
class Blob {
 public:
  explicit Blob(Json& j) : j_(j) {}
  std::vector<std::uint8_t> bytes;
  void f32(const std::string& key, const std::vector<float>& v) { add(key, "f32", v.data(), v.size(), sizeof(float)); }
  void u8(const std::string& key, const std::vector<std::uint8_t>& v) { add(key, "u8", v.data(), v.size(), 1); }
  // Unit quaternions as int16 (q · 32767, the page normalises): half the bytes of float32, 3e-5 resolution.
  void quaternion(const std::string& key, const std::vector<float>& q) {
    std::vector<std::int16_t> s(q.size(), 0);
    for (std::size_t i = 0; i < q.size(); ++i)
      if (std::isfinite(q[i])) s[i] = static_cast<std::int16_t>(std::lround(std::clamp(q[i], -1.0f, 1.0f) * 32767.0f));
    add(key, "i16", s.data(), s.size(), sizeof(std::int16_t));
  }

 private:
  void add(const std::string& key, const char* type, const void* data, std::size_t count, std::size_t size) {
    while (bytes.size() % 4) bytes.push_back(0);
    j_.key(key);
    j_.open('{');
    j_.key("offset");
    j_.value(static_cast<double>(bytes.size()));
    j_.key("count");
    j_.value(static_cast<double>(count));
    j_.key("type");
    j_.value(std::string(type));
    j_.close('}');
    const auto* p = static_cast<const std::uint8_t*>(data);
    bytes.insert(bytes.end(), p, p + count * size);  // little-endian hosts (x86-64, aarch64): the page's byte order
  }
  Json& j_;
};

}  // namespace

ViewEncoding encodeViewData(const ViewData& v) {
  Json j;
  Blob blob(j);
  j.open('{');
  j.field("format", std::string("ppsim-view-1"));
  j.field("source", v.source);
  j.field("kind", v.kind);
  j.field("run", static_cast<double>(v.run));
  j.field("status", v.status);
  j.field("config", v.config_path);
  j.field("ground_altitude", v.ground_altitude);
  j.field("samples", static_cast<double>(v.t.size()));
  j.field("t0", v.t.front());
  j.field("t1", v.t.back());
  blob.f32("t", toFloats(v.t));
  j.field("follow", static_cast<double>(v.follow));
  blob.f32("follow_velocity", v.follow_velocity);
  blob.f32("wind", v.wind);
  j.field("max_tension", v.max_tension);
  j.key("bodies");
  j.open('[');
  for (const ViewBody& b : v.bodies) {
    j.open('{');
    j.field("name", b.name);
    j.field("shape", std::string(viewShapeName(b.shape)));
    j.field("size", b.size);
    j.key("box_axes");
    j.open('[');
    for (double c : {b.box_axes.w(), b.box_axes.x(), b.box_axes.y(), b.box_axes.z()}) j.value(c);
    j.close(']');
    j.field("mass", b.mass);
    j.field("shape_source", b.shape_source);
    blob.f32("position", b.position);
    blob.quaternion("quaternion", b.quaternion);
    j.close('}');
  }
  j.close(']');
  const auto end = [&](const ViewEnd& e) {
    j.open('{');
    j.field("body", static_cast<double>(e.body));
    j.field("point", e.point);
    j.close('}');
  };
  j.key("lines");
  j.open('[');
  for (const ViewLine& l : v.lines) {
    j.open('{');
    j.field("name", l.name);
    j.field("tension_only", l.tension_only);
    j.key("ends");
    j.open('[');
    for (const ViewLineEnds& e : l.ends) {
      j.open('{');
      j.field("from", e.from_time);
      j.key("a");
      end(e.a);
      j.key("b");
      end(e.b);
      j.close('}');
    }
    j.close(']');
    j.key("hidden");
    j.open('[');
    for (const auto& [a, b] : l.hidden) {
      j.open('[');
      j.value(a);
      j.value(b);  // null: for good
      j.close(']');
    }
    j.close(']');
    blob.f32("tension", l.tension);
    j.close('}');
  }
  j.close(']');
  j.key("parachutes");
  j.open('[');
  for (const ViewParachute& p : v.parachutes) {
    j.open('{');
    j.field("name", p.name);
    j.field("body", static_cast<double>(p.body));
    j.field("axis", p.axis);
    j.field("full_drag_area", p.full_drag_area);
    j.field("diameter", p.diameter);
    if (!p.drag_area.empty()) blob.f32("drag_area", p.drag_area);
    if (!p.reef_stage.empty()) blob.u8("reef_stage", p.reef_stage);
    if (!p.phase.empty()) blob.u8("phase", p.phase);
    j.close('}');
  }
  j.close(']');
  for (const char* list : {"events", "stages"}) {
    j.key(list);
    j.open('[');
    for (const ViewEvent& e : std::strcmp(list, "events") == 0 ? v.events : v.stages) {
      j.open('{');
      j.field("name", e.name);
      j.field("time", e.time);
      j.close('}');
    }
    j.close(']');
  }
  j.key("notes");
  j.open('[');
  for (const std::string& n : v.notes) j.value(n);
  j.close(']');
  j.close('}');
  return {std::move(j.out), std::move(blob.bytes)};
}

std::string encodeBase64(const std::vector<std::uint8_t>& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t n = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    for (int s = 18; s >= 0; s -= 6) out += kAlphabet[(n >> s) & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const std::uint32_t n = (bytes[i] << 16) | (two ? bytes[i + 1] << 8 : 0);
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += two ? kAlphabet[(n >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

}  // namespace ppsim::analysis
