// A dispersion file (TOML, docs/dispersions.md): which model parameters vary, how, and how the runs are
// sampled. Paths are resolved against the parsed model config when the file is loaded, so an unknown
// parameter is a located error before any run starts.
#pragma once
#include <toml++/toml.h>

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "montecarlo/distributions.hpp"
#include "montecarlo/key_path.hpp"
#include "montecarlo/sampler.hpp"

namespace ppsim {

// One column of /inputs: one value of the model config. A number is the sampled value itself; a choice
// (bernoulli, categorical) is a number too, 0/1 or the index of its label, which apply() turns into the
// boolean, string or number the model gets (docs/dispersions.md, "Choices").
struct DispersedParameter {
  std::string name;     // concrete key path: "parachute[main1].fill_time"
  std::string pattern;  // the path as written in the file: "parachute[main*].fill_time"
  std::string unit;     // of the value (the key's unit from core/config_units, or the file's `unit`)
  std::vector<KeyStep> steps;
  KeyKind kind = KeyKind::Number;  // what the key holds in the model config
  double config_value = 0.0;       // the value in the model config (a boolean: 0 or 1; a string: 0)
  bool relative = false;           // value = config_value · X; else value = X
  Distribution distribution;       // of X
  int group = -1;                  // its [[correlation]] entry, or -1
  std::size_t source = 0;          // its [[dispersion]] entry

  double valueAt(double u) const { return scale() * sample(distribution, u); }
  double nominalValue() const { return scale() * nominal(distribution); }
  double scale() const { return relative ? config_value : 1.0; }
  // Sets the key in `root` to the value the column's number `value` stands for.
  void apply(toml::table& root, double value) const;
  // The labels a choice's numbers stand for (a categorical's, "false"/"true" of a bernoulli on a boolean
  // key), in the order of their numbers 0, 1, …; empty for a number column.
  std::vector<std::string> labels() const;
  // labels()[value], or "" for a number column.
  std::string labelOf(double value) const;
};

// A Gaussian copula over some columns: z = Φ⁻¹(u) of those columns becomes F z with F Fᵀ = C (the
// symmetric square root V √Λ Vᵀ, which also serves a semi-definite C), and u = Φ(F z).
struct CorrelationGroup {
  std::vector<std::size_t> columns;
  Eigen::MatrixXd matrix, factor;
};

struct DispersionSpec {
  std::string path, text;
  SamplingMethod method = SamplingMethod::Random;
  bool nominal_run = true;
  std::vector<DispersedParameter> parameters;
  std::vector<CorrelationGroup> groups;

  std::vector<std::string> names() const;
  std::vector<std::string> units() const;
  // The values of one run from its unit row (one u per parameter, in column order): copula, then marginals.
  std::vector<double> values(std::vector<double> u) const;
  std::vector<double> nominalValues() const;
  // Sets every dispersed key of `root` to the run's values (one per parameter, in column order).
  void apply(toml::table& root, const std::vector<double>& values) const;
};

// Throws ConfigError "<file>:<line>:<col>: <key.path>: expected X, found Y" (docs/dispersions.md lists the checks).
DispersionSpec loadDispersionString(const std::string& text, const std::string& name, const toml::table& model_root);
DispersionSpec loadDispersionFile(const std::string& path, const toml::table& model_root);

// The keys the loader accepts, as dotted paths ("dispersion.sigma"), in the order docs/dispersions.md lists them.
const std::vector<std::string>& dispersionKeys();

}  // namespace ppsim
