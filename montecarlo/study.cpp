#include "montecarlo/study.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/config/config.hpp"
#include "core/config/reader.hpp"
#include "core/config/table.hpp"
#include "core/errors.hpp"
#include "core/run.hpp"
#include "core/stages.hpp"
#include "montecarlo/io/run_output.hpp"

namespace ppsim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": expected a readable TOML file, found none (cannot open it)");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The row of the sampler that run i uses (runs after the nominal one count from row 0).
std::size_t rowOf(const StudyDefinition& def, std::size_t run) { return def.spec.nominal_run ? run - 1 : run; }

}  // namespace

void checkEveryChoiceLoads(const StudyDefinition& def) {
  // Each choice of a bernoulli or categorical, with the others at their nominal values: a label the model
  // rejects ("skip_ref") is an error of the study, before any run, not a failure of the runs that draw it.
  const std::vector<double> nominal = def.spec.nominalValues();
  for (std::size_t j = 0; j < def.spec.parameters.size(); ++j) {
    const DispersedParameter& p = def.spec.parameters[j];
    if (!isChoice(p.distribution)) continue;
    const std::size_t n =
        std::holds_alternative<Bernoulli>(p.distribution) ? 2 : std::get<Categorical>(p.distribution).labels.size();
    for (std::size_t k = 0; k < n; ++k) {
      std::vector<double> values = nominal;
      values[j] = static_cast<double>(k);
      if (values[j] == nominal[j]) continue;
      try {
        (void)makeRunModel(def, values, 0);
      } catch (const ConfigError& e) {
        const std::string label = p.labelOf(values[j]).empty() ? cfg::num(values[j]) : "\"" + p.labelOf(values[j]) + "\"";
        throw ConfigError(def.spec.path + ": dispersion[" + std::to_string(p.source) + "]: the choice " + p.name + " = " + label +
                          " does not load as a model: " + e.what());
      }
    }
  }
}

StudyDefinition parseStudyModel(const std::string& config_text, const std::string& config_name) {
  StudyDefinition def;
  def.config_path = config_name;
  def.config_text = config_text;
  try {
    def.config_root = toml::parse(config_text, config_name);
  } catch (const toml::parse_error& e) {
    throw ConfigError(cfg::where(config_name, e.source()) + ": TOML syntax error: " + std::string(e.description()));
  }
  // The config itself must load as written, so its own errors are reported with their positions.
  (void)loadStagedModelTable(def.config_root, config_text, config_name);
  return def;
}

StudyDefinition makeStudyFromStrings(const std::string& config_text, const std::string& config_name,
                                     const std::string& dispersion_text, const std::string& dispersion_name, std::uint64_t seed,
                                     std::size_t runs) {
  StudyDefinition def = parseStudyModel(config_text, config_name);
  def.spec = loadDispersionString(dispersion_text, dispersion_name, def.config_root);
  if (def.spec.method == SamplingMethod::Saltelli && !def.spec.groups.empty())
    throw ConfigError(dispersion_name +
                      ": sampling.method: expected independent parameters with \"saltelli\" (Sobol indices of "
                      "correlated inputs are not defined by its estimators), found " +
                      std::to_string(def.spec.groups.size()) + " [[correlation]] table(s)");
  def.seed = seed;
  def.runs = runs;
  if (runs == 0) throw ConfigError("--runs: expected at least 1 run, found 0");
  describeNominalRun(def);
  return def;
}

void describeNominalRun(StudyDefinition& def) {
  StagedModel nominal;
  try {
    nominal = makeRunModel(def, def.spec.nominalValues(), 0);
  } catch (const ConfigError& e) {
    throw ConfigError(def.spec.path + ": the nominal run (every parameter at its nominal value) does not load: " + e.what());
  }
  checkEveryChoiceLoads(def);
  def.view = makeOutputView(nominal);
  def.phases = nominal.phases;
  def.nominal_output_interval = def.view.settings.output_interval;
  def.output_names = {"t_end"};
  def.output_units = {"s"};
  const Model& m = def.view.model;
  for (const Line& l : m.lines) {
    def.output_names.push_back(l.name + ".peak_tension");
    def.output_units.push_back("N");
    def.output_names.push_back(l.name + ".peak_tension_time");
    def.output_units.push_back("s");
  }
  for (const RealBody& b : m.bodies) {
    for (const char* c : {"final_x", "final_y", "final_z"}) {
      def.output_names.push_back(b.name + "." + c);
      def.output_units.push_back("m");
    }
    def.output_names.push_back(b.name + ".final_speed");
    def.output_units.push_back("m/s");
  }
  for (const Event& e : m.events)
    if (e.body >= 0) {
      def.output_names.push_back(e.name + ".speed");
      def.output_units.push_back("m/s");
    }
}

StudyDefinition makeStudy(const std::string& config_path, const std::string& dispersion_path, std::uint64_t seed,
                          std::size_t runs) {
  return makeStudyFromStrings(readText(config_path), config_path, readText(dispersion_path), dispersion_path, seed, runs);
}

void checkSamplingRuns(const StudyDefinition& def) {
  if (def.spec.method != SamplingMethod::Saltelli) return;
  const std::size_t block = def.spec.parameters.size() + 2, rows = def.sampledRows();
  if (rows >= 2 * block && rows % block == 0) return;
  const std::size_t lead = def.spec.nominal_run ? 1 : 0, n = std::max<std::size_t>(2, (rows + block / 2) / block);
  throw ConfigError("--runs: expected " + std::string(lead ? "1 + " : "") +
                    "N (P + 2) runs for saltelli sampling (N >= 2 base rows, P = " + std::to_string(block - 2) + " parameters" +
                    (lead ? ", the nominal run first" : "") + "), e.g. " + std::to_string(lead + n * block) +
                    " for N = " + std::to_string(n) + "; found " + std::to_string(def.runs));
}

std::vector<double> drawAllInputs(const StudyDefinition& def) {
  const std::size_t P = def.spec.parameters.size();
  std::vector<double> out(def.runs * P);
  const Sampler sampler(def.spec.method, def.seed, def.sampledRows(), P);
  for (std::size_t i = 0; i < def.runs; ++i) {
    const std::vector<double> v = def.isNominal(i) ? def.spec.nominalValues() : def.spec.values(sampler.row(rowOf(def, i), i));
    std::copy(v.begin(), v.end(), out.begin() + static_cast<std::ptrdiff_t>(i * P));
  }
  return out;
}

std::vector<double> drawRunInputs(const StudyDefinition& def, std::size_t run) {
  if (def.isNominal(run)) return def.spec.nominalValues();
  const Sampler sampler(def.spec.method, def.seed, def.sampledRows(), def.spec.parameters.size());
  return def.spec.values(sampler.row(rowOf(def, run), run));
}

std::uint64_t runStreamId(const StudyDefinition& def, std::size_t run) { return RunStream(def.seed, run).id(); }

namespace {
// Each sampled run's Dryden turbulence is a different realisation: its seed comes from the run's stream,
// unless a dispersion sets it. The nominal run keeps the config's seed (it is the config's run).
void setTurbulenceSeed(const StudyDefinition& def, toml::table& root, std::size_t run) {
  if (def.isNominal(run)) return;
  for (const auto& p : def.spec.parameters)
    if (p.name == "environment.wind.turbulence.seed") return;
  toml::table* env = root["environment"].as_table();
  toml::table* wind = env ? (*env)["wind"].as_table() : nullptr;
  toml::table* turb = wind ? (*wind)["turbulence"].as_table() : nullptr;
  if (turb) turb->insert_or_assign("seed", static_cast<std::int64_t>(turbulenceSeed(def.seed, run)));
}
}  // namespace

StagedModel makeRunModel(const StudyDefinition& def, const std::vector<double>& values, std::size_t run) {
  toml::table root = def.config_root;
  def.spec.apply(root, values);
  setTurbulenceSeed(def, root, run);
  return loadStagedModelTable(root, def.config_text, def.config_path + " (run " + std::to_string(run) + ")");
}

std::vector<double> computeOutputs(const StudyDefinition& def, const Trajectory& traj, const std::vector<LinePeak>& peaks,
                                   const std::vector<KeyTime>& key_times, double end_time) {
  std::vector<double> out(def.output_names.size(), kNaN);
  out[0] = end_time;
  const std::size_t n = traj.rows();
  for (std::size_t k = 1; k < def.output_names.size(); ++k) {
    const std::string& name = def.output_names[k];
    const std::size_t dot = name.rfind('.');
    const std::string part = name.substr(0, dot), what = name.substr(dot + 1);
    if (what == "speed") {  // an event's body at the firing
      for (const KeyTime& kt : key_times)
        if (kt.name == part) {
          out[k] = kt.velocity.norm();
          break;
        }
      continue;
    }
    if (n == 0) continue;
    if (what == "peak_tension" || what == "peak_tension_time") {
      for (const LinePeak& p : peaks)
        if (p.name == part) out[k] = what == "peak_tension" ? p.tension : p.time;
    } else if (what == "final_speed") {
      double s2 = 0.0;
      for (const char* c : {".vx", ".vy", ".vz"}) {
        const int col = traj.column(part + c);
        if (col < 0) {
          s2 = kNaN;
          break;
        }
        const double v = traj.at(n - 1, static_cast<std::size_t>(col));
        s2 += v * v;
      }
      out[k] = std::sqrt(s2);  // NaN for a body that is not in the last stage
    } else {                   // final_x, final_y, final_z
      const int col = traj.column(part + "." + what.substr(6));
      if (col >= 0) out[k] = traj.at(n - 1, static_cast<std::size_t>(col));
    }
  }
  return out;
}

Trajectory downsample(const Trajectory& traj, double dt) {
  Trajectory out;
  downsample(traj, dt, out);
  return out;
}

void downsample(const Trajectory& traj, double dt, Trajectory& out) {
  out.names = traj.names;
  out.units = traj.units;
  out.values.clear();
  const std::size_t n = traj.rows(), m = traj.names.size();
  if (n == 0) return;
  std::vector<int> quat_w;  // columns of each quaternion's w (x, y, z follow)
  for (std::size_t c = 0; c < m; ++c)
    if (traj.names[c].size() > 3 && traj.names[c].compare(traj.names[c].size() - 3, 3, ".qw") == 0)
      quat_w.push_back(static_cast<int>(c));
  const double t0 = traj.at(0, 0), tl = traj.at(n - 1, 0);
  out.values.reserve(static_cast<std::size_t>(std::min((tl - t0) / dt + 2.0, 1e7)) * m);
  std::size_t r = 0;
  for (long k = 0;; ++k) {
    const double t = t0 + static_cast<double>(k) * dt;
    if (t > tl + 1e-9 * dt) break;
    while (r + 1 < n - 1 && traj.at(r + 1, 0) <= t) ++r;
    const std::size_t r1 = std::min(r + 1, n - 1);
    const double ta = traj.at(r, 0), tb = traj.at(r1, 0);
    if (ta == t) {  // on a simulated sample (the default rate): the row as it is
      const auto row = traj.values.begin() + static_cast<std::ptrdiff_t>(r * m);
      out.values.insert(out.values.end(), row, row + static_cast<std::ptrdiff_t>(m));
      continue;
    }
    const double f = tb > ta ? std::clamp((t - ta) / (tb - ta), 0.0, 1.0) : 0.0;
    const std::size_t base = out.values.size();
    out.values.push_back(t);
    for (std::size_t c = 1; c < m; ++c) out.values.push_back(traj.at(r, c) + f * (traj.at(r1, c) - traj.at(r, c)));
    for (int w : quat_w) {
      double norm = 0.0;
      for (int j = 0; j < 4; ++j)
        norm += out.values[base + static_cast<std::size_t>(w + j)] * out.values[base + static_cast<std::size_t>(w + j)];
      norm = std::sqrt(norm);
      if (norm > 0.0)
        for (int j = 0; j < 4; ++j) out.values[base + static_cast<std::size_t>(w + j)] /= norm;
    }
  }
}

std::optional<std::size_t> downsampledPrefix(const Trajectory& traj, double dt) {
  // downsample's walk over the grid, without its copies: every grid instant must pick the row of its own index
  // and be on it (the branch that copies the row as it is).
  const std::size_t n = traj.rows();
  if (n == 0) return 0;
  const double t0 = traj.at(0, 0), tl = traj.at(n - 1, 0);
  std::size_t r = 0, k = 0;
  for (;; ++k) {
    const double t = t0 + static_cast<double>(k) * dt;
    if (t > tl + 1e-9 * dt) break;
    while (r + 1 < n - 1 && traj.at(r + 1, 0) <= t) ++r;
    if (r != k || traj.at(r, 0) != t) return std::nullopt;
  }
  return k;
}

RunResult executeRun(const StudyDefinition& def, std::size_t run, const std::vector<double>& values, const RunOptions& opt) {
  RunResult res;
  res.index = run;
  res.stream = runStreamId(def, run);
  res.outputs.assign(def.output_names.size(), kNaN);
  const auto t0 = std::chrono::steady_clock::now();
  try {
    StagedModel sm;
    try {
      sm = makeRunModel(def, values, run);
    } catch (const ConfigError& e) {
      res.ok = false;
      res.reason = std::string("config: ") + e.what();
      res.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return res;
    }
    RunLimits limits;
    limits.wall_time = opt.wall_limit;
    limits.record_trajectory = true;
    // A trajectory that is not kept serves the outputs alone: its last instant, and the lines' peak tensions
    // over the samples, which the run tracks without storing its rows (computeOutputs).
    limits.trajectory_samples = opt.keep_trajectory || opt.full_trajectory;
    limits.line_peaks = true;
    // The rows of this thread's previous run: their memory is this run's (no fresh big block, no page faults).
    thread_local Trajectory storage;
    RunOutcome o = simulateStaged(sm, limits, std::move(storage));
    res.ok = o.ok;
    res.reason = o.reason;
    res.end_time = o.end_time;
    res.steps = o.steps;
    res.rhs_evaluations = o.rhs_evaluations;
    res.other_evaluations = o.other_evaluations;
    for (const KeyTime& kt : o.key_times) {
      bool seen = false;
      for (const KeyTime& e : res.key_times) seen = seen || e.name == kt.name;
      if (!seen) res.key_times.push_back(kt);
    }
    // A model that ends its runs by an event (a landing) and got to simulation.end_time without one passed
    // its simulated-time limit: the run failed (its key times and outputs so far are kept).
    if (res.ok) {
      std::vector<std::string> enders;
      bool ended = false;
      for (const Event& e : def.view.model.events)
        if (e.end) {
          enders.push_back(e.name);
          for (const KeyTime& kt : res.key_times) ended = ended || kt.name == e.name;
        }
      if (!enders.empty() && !ended) {
        res.ok = false;
        std::ostringstream os;
        os << "simulated-time limit: simulation.end_time = " << o.end_time << " s reached before an event that ends the run (";
        for (std::size_t k = 0; k < enders.size(); ++k) os << (k ? ", " : "") << enders[k];
        os << ")";
        res.reason = os.str();
      }
    }
    res.outputs = computeOutputs(def, o.trajectory, o.line_peaks, res.key_times, o.end_time);
    res.line_peaks = std::move(o.line_peaks);
    if (opt.full_trajectory) {
      res.trajectory = std::move(o.trajectory);
      res.has_trajectory = true;
      std::ostringstream text;
      toml::table root = def.config_root;
      def.spec.apply(root, values);
      setTurbulenceSeed(def, root, run);
      text << "# " << def.config_path << ", run " << run << " of a dispersion study (" << def.spec.path << ", seed " << def.seed
           << "): the values of the run set\n"
           << root << "\n";
      res.model = makeOutputView(sm);
      res.model.text = text.str();
    } else if (opt.keep_trajectory) {
      const double dt = opt.trajectory_interval > 0.0 ? opt.trajectory_interval : def.nominal_output_interval;
      // At the run's own output interval the grid's rows are the simulated ones: packed from where they are.
      if (const std::optional<std::size_t> rows = downsampledPrefix(o.trajectory, dt)) {
        res.packed = packTrajectory(def.view.model, o.trajectory, *rows, opt.compression);
      } else {
        thread_local Trajectory kept;
        downsample(o.trajectory, dt, kept);
        res.packed = packTrajectory(def.view.model, kept, opt.compression);
      }
      res.has_trajectory = true;
    }
    if (!opt.full_trajectory) storage = std::move(o.trajectory);
  } catch (const std::exception& e) {  // anything else a run throws stays with the run
    res.ok = false;
    res.reason = std::string("error: ") + e.what();
  }
  res.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace ppsim
