// What `ppsim calibrate` writes: calib.h5 (docs/output.md), the fitted model (--write-model) and the dispersion
// file of the per-drop reconstructions (--write-dispersions).
#include <algorithm>
#include <charconv>
#include <tuple>
#include <cmath>
#include <sstream>

#include "analysis/calibrate/calibrate.hpp"
#include "analysis/statistics.hpp"
#include "core/config/reader.hpp"
#include "core/errors.hpp"
#include "montecarlo/io/h5.hpp"

namespace ppsim::calib {

namespace {

const char* kindName(TargetKind k) { return k == TargetKind::KeyTime ? "event" : k == TargetKind::Phase ? "phase" : "output"; }

// The shortest text that reads back as v.
std::string exact(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, res.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // a TOML float
  return s;
}

std::vector<double> rowMajor(const Eigen::MatrixXd& m) {
  std::vector<double> out;
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out.push_back(m(i, j));
  return out;
}

void writeMatrix(hid_t g, const std::string& name, const Eigen::MatrixXd& m, const std::string& units) {
  const std::vector<double> v = rowMajor(m);
  h5::writeDoubles(g, name, {static_cast<hsize_t>(m.rows()), static_cast<hsize_t>(m.cols())}, v.data(), units);
}

void writeVector(hid_t g, const std::string& name, const std::vector<double>& v, const std::string& units) {
  h5::writeDoubles(g, name, {static_cast<hsize_t>(v.size())}, v.data(), units);
}

const toml::node* nodeAt(const toml::table& root, const std::vector<KeyStep>& steps) {
  const toml::node* n = &root;
  for (const KeyStep& s : steps) {
    if (!n) return nullptr;
    if (const auto* key = std::get_if<std::string>(&s))
      n = n->is_table() ? n->as_table()->get(*key) : nullptr;
    else
      n = n->is_array() ? n->as_array()->get(std::get<std::size_t>(s)) : nullptr;
  }
  return n;
}

std::string joined(const std::vector<std::string>& v) { return cfg::join(v, ", ", false); }

}  // namespace

void writeCalibration(const std::string& path, const Calibration& c, const std::string& created_utc) {
  h5::AtomicFile file(path);
  const hid_t f = file.id();
  {
    h5::Handle meta = h5::makeGroup(f, "meta");
    h5::writeStringAttribute(meta.id(), "ppsim_version", PPSIM_VERSION);
    h5::writeStringAttribute(meta.id(), "created_utc", created_utc);
    h5::writeStringAttribute(meta.id(), "model", c.model_path);
    h5::writeStringAttribute(meta.id(), "tests", c.tests_path);
    h5::writeStringAttribute(meta.id(), "fit", c.fit_path);
    h5::writeStringAttribute(meta.id(), "conditions", c.conditions_path);
    h5::writeStringAttribute(meta.id(), "mode", c.per_drop ? "per_drop" : "joint");
    h5::writeStringAttribute(meta.id(), "illustrative", c.illustrative ? "true" : "false");
    h5::writeStringAttribute(meta.id(), "fit_text", c.spec.text);
    h5::writeU64Attribute(meta.id(), "threads", static_cast<std::uint64_t>(c.threads));
    h5::writeU64Attribute(meta.id(), "simulations", c.simulations);
    h5::writeDoubleAttribute(meta.id(), "wall_time", c.wall_time);
  }
  {
    h5::Handle g = h5::makeGroup(f, "parameters");
    std::vector<std::string> names, units;
    std::vector<double> model, start, lo, hi, scale;
    for (const FitParameter& p : c.spec.parameters) {
      names.push_back(p.name), units.push_back(p.unit), model.push_back(p.model_value), start.push_back(p.start);
      lo.push_back(p.lower), hi.push_back(p.upper), scale.push_back(p.scale);
    }
    h5::writeStrings(g.id(), "names", names);
    h5::writeStrings(g.id(), "units", units);
    const std::string u = "per parameter: /parameters/units";
    writeVector(g.id(), "model_value", model, u);
    writeVector(g.id(), "start", start, u);
    writeVector(g.id(), "lower", lo, u);
    writeVector(g.id(), "upper", hi, u);
    writeVector(g.id(), "scale", scale, u);
  }
  {
    h5::Handle g = h5::makeGroup(f, "targets");
    std::vector<std::string> names, kinds, units;
    std::vector<double> sigma;
    for (const FitTarget& t : c.spec.targets)
      names.push_back(t.name), kinds.push_back(kindName(t.kind)), units.push_back(t.unit), sigma.push_back(t.sigma);
    h5::writeStrings(g.id(), "names", names);
    h5::writeStrings(g.id(), "kinds", kinds);
    h5::writeStrings(g.id(), "units", units);
    writeVector(g.id(), "sigma", sigma, "per target: /targets/units");
  }
  {
    h5::Handle g = h5::makeGroup(f, "drops");
    std::vector<std::string> ids;
    for (const DropData& d : c.drops) ids.push_back(d.id);
    h5::writeStrings(g.id(), "names", ids);
    h5::writeStrings(g.id(), "condition_names", c.conditions.names.empty() ? std::vector<std::string>{} : c.conditions.names);
    Eigen::MatrixXd cond(static_cast<Eigen::Index>(c.drops.size()), static_cast<Eigen::Index>(c.conditions.names.size()));
    for (std::size_t d = 0; d < c.drops.size(); ++d)
      for (std::size_t k = 0; k < c.conditions.names.size(); ++k)
        cond(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(k)) = c.drops[d].conditions[k];
    writeMatrix(g.id(), "conditions", cond, "SI, as the model config");
  }
  h5::Handle fits = h5::makeGroup(f, "fits");
  std::vector<std::string> fit_names;
  for (std::size_t k = 0; k < c.fits.size(); ++k) {
    const FitResult& r = c.fits[k];
    fit_names.push_back(r.name);
    h5::Handle g = h5::makeGroup(fits.id(), std::to_string(k));
    h5::writeStringAttribute(g.id(), "name", r.name);
    h5::writeStringAttribute(g.id(), "status", r.status);
    h5::writeStringAttribute(g.id(), "identified", r.identified ? "true" : "false");
    h5::writeStringAttribute(g.id(), "solver_report", r.solver_report);
    h5::writeU64Attribute(g.id(), "iterations", static_cast<std::uint64_t>(std::max(0, r.iterations)));
    h5::writeU64Attribute(g.id(), "simulations", r.simulations);
    h5::writeDoubleAttribute(g.id(), "residual_variance", r.residual_variance);
    h5::writeDoubleAttribute(g.id(), "wall_time", r.wall_time);
    std::vector<std::string> drops;
    for (std::size_t d : r.drops) drops.push_back(c.drops[d].id);
    h5::writeStrings(g.id(), "drops", drops);
    const std::string u = "per parameter: /parameters/units";
    writeVector(g.id(), "value", r.value, u);
    writeVector(g.id(), "start", r.start, u);
    writeVector(g.id(), "std_error", r.std_error, u);
    writeMatrix(g.id(), "covariance", r.covariance, "products of /parameters/units");
    writeMatrix(g.id(), "correlation", r.correlation, "1");
    writeVector(g.id(), "singular_values",
                std::vector<double>(r.singular_values.data(), r.singular_values.data() + r.singular_values.size()), "1");
    writeMatrix(g.id(), "singular_vectors", r.singular_vectors, "1");
    h5::writeStrings(g.id(), "verdict", r.verdict);
    h5::writeStrings(g.id(), "null_combinations", r.null_combinations);
    writeMatrix(g.id(), "simulated", r.simulated, "per target: /targets/units");
    writeMatrix(g.id(), "measured", r.measured, "per target: /targets/units");
    writeMatrix(g.id(), "residual", r.simulated - r.measured, "per target: /targets/units");
    writeVector(g.id(), "cost_history", r.cost_history, "1");
  }
  h5::writeStrings(fits.id(), "names", fit_names);
  file.commit();
}

std::string fittedModelText(const Calibration& c, const StudyDefinition& model) {
  if (c.per_drop || c.fits.size() != 1)
    throw ConfigError("--write-model: expected a joint fit (one parameter set), found --per-drop (use --write-dispersions)");
  const FitResult& fit = c.fits[0];
  if (!c.ok())
    throw std::runtime_error("--write-model: not written: the fit is " + fit.status +
                             (fit.identified ? "" : ", not every parameter identified") + " (" + c.fit_path + ")");
  std::vector<std::string> lines;
  {
    std::istringstream in(model.config_text);
    std::string l;
    while (std::getline(in, l)) lines.push_back(l);
  }
  // From the last key back, so that two numbers on one line ("velocity = [0.0, -3.0, 0.0]") keep their columns.
  std::vector<std::tuple<std::size_t, std::size_t, std::string>> edits;  // line, column, text
  for (std::size_t j = 0; j < c.spec.parameters.size(); ++j) {
    const FitParameter& p = c.spec.parameters[j];
    for (std::size_t k = 0; k < p.key_steps.size(); ++k) {
      const toml::node* n = nodeAt(model.config_root, p.key_steps[k]);
      if (!n || n->source().begin.line == 0)
        throw std::runtime_error("--write-model: cannot locate " + p.key_names[k] + " in " + model.config_path);
      edits.emplace_back(n->source().begin.line - 1, n->source().begin.column - 1, exact(fit.value[j]));
    }
  }
  std::sort(edits.rbegin(), edits.rend());
  for (const auto& [li, col, text] : edits) {
    std::string& l = lines.at(li);
    std::size_t end = col;
    while (end < l.size() && l[end] != ',' && l[end] != ']' && l[end] != '}' && l[end] != '#' && l[end] != ' ' && l[end] != '\t')
      ++end;
    l.replace(col, end - col, text);
  }
  std::ostringstream os;
  os << "# Calibrated by ppsim calibrate " << PPSIM_VERSION << ": fit " << c.fit_path << " to " << c.tests_path
     << " (joint fit of " << c.drops.size() << " drop(s): " << fit.status
     << (fit.identified ? "" : ", NOT every parameter identified") << ").\n";
  if (c.illustrative)
    os << "# ILLUSTRATIVE test data, not measurements: these fitted values say nothing about the real system.\n";
  for (std::size_t j = 0; j < c.spec.parameters.size(); ++j)
    os << "#   " << c.spec.parameters[j].name << " = " << cfg::num(fit.value[j]) << " ± " << cfg::num(fit.std_error[j]) << " "
       << c.spec.parameters[j].unit << " (model " << cfg::num(c.spec.parameters[j].model_value) << "; " << fit.verdict[j]
       << ")\n";
  for (const std::string& l : lines) os << l << "\n";
  return os.str();
}

std::string dispersionText(const Calibration& c) {
  if (!c.per_drop || c.fits.size() < 2)
    throw ConfigError("--write-dispersions: expected --per-drop reconstructions of at least two drops, found " +
                      std::string(c.per_drop ? "one drop" : "a joint fit (add --per-drop)"));
  for (const FitResult& f : c.fits)
    if (f.status != "converged" || !f.identified)
      throw std::runtime_error("--write-dispersions: not written: the reconstruction of drop " + f.name + " is " + f.status +
                               (f.identified ? "" : ", not every parameter identified") + " (" + c.fit_path + ")");
  const std::size_t P = c.spec.parameters.size(), n = c.fits.size();
  std::vector<std::string> drop_ids;
  for (const FitResult& f : c.fits) drop_ids.push_back(f.name);
  std::ostringstream os;
  os << "# Dispersions from ppsim calibrate --per-drop " << PPSIM_VERSION << ": fit " << c.fit_path << " to " << c.tests_path
     << ", one reconstruction per drop (" << joined(drop_ids) << ").\n"
     << "# Each distribution: the mean and standard deviation (n - 1) of the reconstructed values; lognormal when the\n"
     << "# parameter's lower bound is >= 0 and every reconstruction > 0, else normal (docs/calibrate.md).\n";
  if (c.illustrative)
    os << "# ILLUSTRATIVE test data, not measurements: these distributions say nothing about the real system.\n";
  std::vector<std::vector<double>> values(P);
  std::vector<double> sd(P);
  for (std::size_t j = 0; j < P; ++j) {
    for (const FitResult& f : c.fits) values[j].push_back(f.value[j]);
    const analysis::Moments m = analysis::computeMoments(values[j]);
    sd[j] = m.std;
    const FitParameter& p = c.spec.parameters[j];
    const bool positive = p.lower >= 0.0 && m.min > 0.0;
    std::string list;
    for (std::size_t d = 0; d < n; ++d) list += (d ? ", " : "") + drop_ids[d] + " " + cfg::num(values[j][d]);
    os << "\n# n = " << n << " drops (" << list << ") [" << p.unit << "]"
       << (p.key_names.size() > 1 ? "; fitted as one shared value, drawn here for each of its " +
                                        std::to_string(p.key_names.size()) + " keys independently (not correlated)"
                                  : "")
       << "\n"
       << "[[dispersion]]\npath = \"" << p.name << "\"\ndistribution = \"" << (positive ? "lognormal" : "normal") << "\"\n"
       << "mean = " << exact(m.mean) << "\nsigma = " << exact(m.std) << "\n";
  }
  std::vector<std::size_t> varying;
  for (std::size_t j = 0; j < P; ++j)
    if (sd[j] > 0.0 && c.spec.parameters[j].key_names.size() == 1) varying.push_back(j);
  if (varying.size() >= 2) {
    os << "\n# The sample correlation of the reconstructions (n = " << n
       << "; with n <= the number of parameters it is singular).\n"
       << "[[correlation]]\nparameters = [";
    for (std::size_t a = 0; a < varying.size(); ++a) os << (a ? ", " : "") << "\"" << c.spec.parameters[varying[a]].name << "\"";
    os << "]\nmatrix = [\n";
    for (std::size_t a : varying) {
      os << "  [";
      for (std::size_t b = 0; b < varying.size(); ++b) {
        const std::size_t i = a, j = varying[b];
        double r = 1.0;
        if (i != j) {
          const double mi = analysis::computeMoments(values[i]).mean, mj = analysis::computeMoments(values[j]).mean;
          double s = 0.0;
          for (std::size_t d = 0; d < n; ++d) s += (values[i][d] - mi) * (values[j][d] - mj);
          r = std::clamp(s / (static_cast<double>(n - 1) * sd[i] * sd[j]), -1.0, 1.0);
        }
        os << (b ? ", " : "") << exact(r);
      }
      os << "],\n";
    }
    os << "]\n";
  }
  return os.str();
}

}  // namespace ppsim::calib
