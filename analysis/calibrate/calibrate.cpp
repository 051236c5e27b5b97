// The least-squares fit of `ppsim calibrate` (docs/calibrate.md): Ceres Solver's Levenberg–Marquardt trust
// region with bounds, on residuals r = (simulated − measured)/σ; the Jacobian by two-point central differences
// (each column two simulations per drop), its simulations run on OpenMP threads.
#include <omp.h>

#include <ceres/ceres.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "analysis/calibrate/calibrate.hpp"
#include "core/config/reader.hpp"
#include "core/errors.hpp"

namespace ppsim::calib {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One simulation: the target values of drop d at parameters p (physical units); NaN where a target is not
// reached; `reason` says why the simulation failed.
struct SimResult {
  std::vector<double> values;
  std::string reason;
  bool ok = false;
};

// The simulations of one fit: the model definition whose spec holds the fitted parameters then the drop's
// conditions, so executeRun (the dispersion driver's one run) sets them and simulates.
class Simulations {
 public:
  Simulations(const StudyDefinition& def, const FitSpec& spec, const std::vector<DropData>& drops, int threads)
      : def_(def), spec_(spec), drops_(drops), threads_(threads) {}

  SimResult run(const double* p, std::size_t drop) const {
    std::vector<double> values;
    for (std::size_t j = 0; j < spec_.parameters.size(); ++j)
      values.insert(values.end(), spec_.parameters[j].key_steps.size(), p[j]);
    values.insert(values.end(), drops_[drop].conditions.begin(), drops_[drop].conditions.end());
    const RunResult r = executeRun(def_, 0, values, RunOptions{});
    ++count_;
    SimResult out;
    out.ok = r.ok;
    out.reason = r.reason;
    std::vector<std::string> names;
    std::vector<double> times;
    for (const KeyTime& kt : r.key_times) names.push_back(kt.name), times.push_back(kt.time);
    for (const FitTarget& t : spec_.targets) {
      double v = kNaN;
      switch (t.kind) {
        case TargetKind::KeyTime:
          for (std::size_t k = 0; k < names.size(); ++k)
            if (names[k] == t.name) v = times[k];
          break;
        case TargetKind::Phase:
          v = phaseDuration(def_.phases[t.index], names, times.data());
          break;
        case TargetKind::Output:
          v = r.outputs[t.index];
          break;
      }
      out.values.push_back(v);
    }
    return out;
  }

  // Every (parameter vector, drop) pair of `points` × `drops`, in parallel; results in the same order.
  std::vector<SimResult> runAll(const std::vector<std::vector<double>>& points, const std::vector<std::size_t>& drops) const {
    const std::size_t n = points.size() * drops.size();
    std::vector<SimResult> out(n);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads_)
    for (long k = 0; k < static_cast<long>(n); ++k) {
      const auto i = static_cast<std::size_t>(k);
      out[i] = run(points[i / drops.size()].data(), drops[i % drops.size()]);
    }
    return out;
  }

  std::size_t count() const { return count_.load(); }

 private:
  const StudyDefinition& def_;
  const FitSpec& spec_;
  const std::vector<DropData>& drops_;
  int threads_;
  mutable std::atomic<std::size_t> count_{0};
};

// The residuals of one fit as one Ceres residual block over the scaled parameters z = p / scale.
class FitCost final : public ceres::CostFunction {
 public:
  FitCost(const Simulations& sims, const FitSpec& spec, const std::vector<DropData>& drops, std::vector<std::size_t> fit_drops,
          double step)
      : sims_(sims), spec_(spec), drops_(drops), fit_drops_(std::move(fit_drops)), step_(step) {
    set_num_residuals(static_cast<int>(fit_drops_.size() * spec.targets.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(spec.parameters.size()));
  }

  // Ceres asks for the residuals at a candidate, then for the residuals and the Jacobian at an accepted one
  // (sometimes twice): the last point of each kind is remembered, so no simulation runs twice. The
  // simulations are a function of z alone, so this changes no number.
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const std::size_t P = spec_.parameters.size(), T = spec_.targets.size(), D = fit_drops_.size();
    const double* z = parameters[0];
    const std::vector<double> zv(z, z + P);
    const bool want_j = jacobians && jacobians[0];
    const std::size_t m = static_cast<std::size_t>(num_residuals());
    if (zv == last_z_) {  // both known
      std::copy(last_residuals_.begin(), last_residuals_.end(), residuals);
      if (want_j) std::copy(last_jacobian_.begin(), last_jacobian_.end(), jacobians[0]);
      return true;
    }
    const bool have_r = zv == last_r_z_;
    if (have_r && !want_j) {
      std::copy(last_r_residuals_.begin(), last_r_residuals_.end(), residuals);
      return true;
    }
    std::vector<std::vector<double>> points;
    if (!have_r) points.push_back(physical(z));
    std::vector<double> zlo(P), zhi(P);
    if (want_j) {
      for (std::size_t j = 0; j < P; ++j) {
        const FitParameter& fp = spec_.parameters[j];
        zlo[j] = std::max(z[j] - step_, fp.lower / fp.scale);
        zhi[j] = std::min(z[j] + step_, fp.upper / fp.scale);
        std::vector<double> lo(zv), hi(zv);
        lo[j] = zlo[j], hi[j] = zhi[j];
        points.push_back(physical(lo.data()));
        points.push_back(physical(hi.data()));
      }
    }
    const std::vector<SimResult> res = sims_.runAll(points, fit_drops_);
    last_failure_.clear();
    for (const SimResult& r : res)
      if (!r.ok || std::any_of(r.values.begin(), r.values.end(), [](double v) { return !std::isfinite(v); })) {
        last_failure_ = r.ok ? "a target not reached" : r.reason;
        return false;  // Ceres rejects the step and shrinks the trust region
      }
    if (have_r) {
      std::copy(last_r_residuals_.begin(), last_r_residuals_.end(), residuals);
    } else {
      for (std::size_t d = 0; d < D; ++d)
        for (std::size_t t = 0; t < T; ++t)
          residuals[d * T + t] = (res[d].values[t] - drops_[fit_drops_[d]].measured[t]) / spec_.targets[t].sigma;
      last_r_z_ = zv;
      last_r_residuals_.assign(residuals, residuals + m);
    }
    if (want_j) {
      const std::size_t first = have_r ? 0 : D;  // the difference points follow the centre's simulations
      for (std::size_t j = 0; j < P; ++j) {
        const SimResult* lo = &res[first + 2 * j * D];
        const SimResult* hi = &res[first + (2 * j + 1) * D];
        const double dz = zhi[j] - zlo[j];
        for (std::size_t d = 0; d < D; ++d)
          for (std::size_t t = 0; t < T; ++t)
            jacobians[0][(d * T + t) * P + j] = (hi[d].values[t] - lo[d].values[t]) / (spec_.targets[t].sigma * dz);
      }
      last_z_ = zv;
      last_residuals_.assign(residuals, residuals + m);
      last_jacobian_.assign(jacobians[0], jacobians[0] + m * P);
    }
    return true;
  }

  std::vector<double> physical(const double* z) const {
    std::vector<double> p(spec_.parameters.size());
    for (std::size_t j = 0; j < p.size(); ++j) p[j] = z[j] * spec_.parameters[j].scale;
    return p;
  }

  const std::string& lastFailure() const { return last_failure_; }

 private:
  const Simulations& sims_;
  const FitSpec& spec_;
  const std::vector<DropData>& drops_;
  std::vector<std::size_t> fit_drops_;
  double step_;
  mutable std::vector<double> last_z_, last_residuals_, last_jacobian_;  // the last point with its Jacobian
  mutable std::vector<double> last_r_z_, last_r_residuals_;              // the last point evaluated
  mutable std::string last_failure_;
};

class CostHistory final : public ceres::IterationCallback {
 public:
  explicit CostHistory(std::vector<double>& costs) : costs_(costs) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration == 0 || s.step_is_successful) costs_.push_back(s.cost);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  std::vector<double>& costs_;
};

std::string fixed(double v, int digits) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
}

// Standard errors, correlations and verdicts from the Jacobian J (m × P, of the residuals in z) at the optimum.
void analyse(const Eigen::MatrixXd& J, const Eigen::VectorXd& r, const FitSpec& spec, FitResult& fit) {
  const auto P = static_cast<Eigen::Index>(spec.parameters.size());
  const auto m = J.rows();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinU | Eigen::ComputeFullV);
  fit.singular_values = Eigen::VectorXd::Zero(P);
  fit.singular_values.head(svd.singularValues().size()) = svd.singularValues();
  fit.singular_vectors = svd.matrixV();
  const double smax = fit.singular_values.size() ? fit.singular_values[0] : 0.0;
  const double cut = spec.solver.identifiability_tolerance * smax;
  fit.residual_variance = m > P ? r.squaredNorm() / static_cast<double>(m - P) : kNaN;
  // With m = P no residual is left to estimate s² from: the σ's are taken as given (s² = 1).
  const double s2 = spec.solver.covariance == CovarianceRule::Scaled && m > P ? fit.residual_variance : 1.0;
  // (Jᵀ J)⁻¹ = V Σ⁻² Vᵀ in z; in p: diag(scale) (…) diag(scale). A near-zero σ_k gives an infinite variance along v_k.
  Eigen::VectorXd scale(P);
  for (Eigen::Index j = 0; j < P; ++j) scale[j] = spec.parameters[static_cast<std::size_t>(j)].scale;
  Eigen::MatrixXd cz = Eigen::MatrixXd::Zero(P, P);
  std::vector<Eigen::Index> null;
  for (Eigen::Index k = 0; k < P; ++k) {
    const double sk = fit.singular_values[k];
    if (!(sk > cut) || sk == 0.0) {
      null.push_back(k);
      continue;
    }
    cz += fit.singular_vectors.col(k) * fit.singular_vectors.col(k).transpose() / (sk * sk);
  }
  fit.covariance = s2 * scale.asDiagonal() * cz * scale.asDiagonal();
  fit.correlation = Eigen::MatrixXd::Constant(P, P, kNaN);
  fit.std_error.assign(static_cast<std::size_t>(P), kNaN);
  fit.verdict.assign(static_cast<std::size_t>(P), "identified");
  fit.identified = null.empty();
  for (Eigen::Index j = 0; j < P; ++j) fit.std_error[static_cast<std::size_t>(j)] = std::sqrt(fit.covariance(j, j));
  for (Eigen::Index k : null) {
    const Eigen::VectorXd v = fit.singular_vectors.col(k);
    std::string combo;
    for (Eigen::Index j = 0; j < P; ++j) {
      if (std::abs(v[j]) < 0.1) continue;
      const FitParameter& fp = spec.parameters[static_cast<std::size_t>(j)];
      combo += (combo.empty() ? (v[j] < 0 ? "-" : "") : (v[j] < 0 ? " - " : " + ")) + fixed(std::abs(v[j]), 3) + "·" + fp.name +
               "/" + cfg::num(fp.scale);
      fit.std_error[static_cast<std::size_t>(j)] = std::numeric_limits<double>::infinity();
    }
    const std::string why =
        smax == 0.0 || fit.singular_values[k] == 0.0
            ? (null.size() == static_cast<std::size_t>(P) && smax == 0.0 ? "no target moves with any parameter"
                                                                         : "moves no target")
            : "singular value " + cfg::num(fit.singular_values[k] / smax) + " of the largest";
    fit.null_combinations.push_back(combo + " (" + why + ")");
    for (Eigen::Index j = 0; j < P; ++j)
      if (std::abs(v[j]) >= 0.1) {
        const bool alone = std::abs(v[j]) > 0.99;
        fit.verdict[static_cast<std::size_t>(j)] =
            alone ? "not identified: " + why : "not identified: the data cannot separate " + combo;
      }
  }
  for (Eigen::Index i = 0; i < P; ++i)
    for (Eigen::Index j = 0; j < P; ++j)
      if (std::isfinite(fit.std_error[static_cast<std::size_t>(i)]) && std::isfinite(fit.std_error[static_cast<std::size_t>(j)]))
        fit.correlation(i, j) =
            fit.covariance(i, j) / (fit.std_error[static_cast<std::size_t>(i)] * fit.std_error[static_cast<std::size_t>(j)]);
  for (std::size_t j = 0; j < spec.parameters.size(); ++j) {
    const FitParameter& fp = spec.parameters[j];
    // Not in the null space, but the data pin it down worse than its own size: say so.
    if (fit.verdict[j] == "identified" && fit.std_error[j] > fp.scale)
      fit.verdict[j] = "identified, weakly: standard error " + cfg::num(fit.std_error[j] / fp.scale) + " × its scale";
    if (fit.verdict[j] == "identified" && (fit.value[j] <= fp.lower || fit.value[j] >= fp.upper))
      fit.verdict[j] = "identified, at a bound (" + cfg::num(fit.value[j] <= fp.lower ? fp.lower : fp.upper) +
                       "): its standard error assumes the bound is not active";
  }
}

// Simulated values (drops × targets) from the residuals.
Eigen::MatrixXd simulatedFrom(const std::vector<double>& r, const FitSpec& spec, const std::vector<DropData>& drops,
                              const std::vector<std::size_t>& fit_drops, Eigen::MatrixXd& measured) {
  const std::size_t T = spec.targets.size();
  Eigen::MatrixXd sim(static_cast<Eigen::Index>(fit_drops.size()), static_cast<Eigen::Index>(T));
  measured.resize(sim.rows(), sim.cols());
  for (std::size_t d = 0; d < fit_drops.size(); ++d)
    for (std::size_t t = 0; t < T; ++t) {
      const double m = drops[fit_drops[d]].measured[t];
      measured(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(t)) = m;
      sim(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(t)) = m + r[d * T + t] * spec.targets[t].sigma;
    }
  return sim;
}

FitResult fitOne(const std::string& name, const std::vector<std::size_t>& fit_drops, const Simulations& sims, const FitSpec& spec,
                 const std::vector<DropData>& drops, double step) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t sims_before = sims.count();
  const std::size_t P = spec.parameters.size(), m = fit_drops.size() * spec.targets.size();
  FitResult fit;
  fit.name = name;
  fit.drops = fit_drops;
  for (const FitParameter& fp : spec.parameters) fit.start.push_back(fp.start);
  if (m < P)
    throw ConfigError(spec.path + ": fit " + cfg::inQuotes(name) + ": expected at least as many measurements as parameters (" +
                      std::to_string(P) + "), found " + std::to_string(m) + " (" + std::to_string(fit_drops.size()) +
                      " drop(s) × " + std::to_string(spec.targets.size()) + " target(s))");
  auto* cost = new FitCost(sims, spec, drops, fit_drops, step);
  std::vector<double> z(P);
  for (std::size_t j = 0; j < P; ++j) z[j] = spec.parameters[j].start / spec.parameters[j].scale;
  // The start: every simulation must run and reach every target, else the fit cannot begin (bad input).
  std::vector<double> r(m), jac(m * P);
  {
    double* jp = jac.data();
    const double* zp = z.data();
    if (!cost->Evaluate(&zp, r.data(), &jp)) {
      const std::string why = cost->lastFailure();
      delete cost;
      throw ConfigError(spec.path + ": fit " + cfg::inQuotes(name) +
                        ": expected every simulation at the start values (and one difference step from them) to reach "
                        "every target, found " +
                        why);
    }
  }
  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J0(
      jac.data(), static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(P));
  fit.value = fit.start;
  fit.cost_history.push_back(0.5 * Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(m)).squaredNorm());
  analyse(J0, Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(m)), spec, fit);
  if (!fit.identified) {  // never fit a direction the data do not see: stop, and say which
    fit.status = "stopped: unidentifiable at the start values";
    fit.simulated = simulatedFrom(r, spec, drops, fit_drops, fit.measured);
    fit.simulations = sims.count() - sims_before;
    fit.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    delete cost;
    return fit;
  }
  fit.cost_history.clear();
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, z.data());
  for (std::size_t j = 0; j < P; ++j) {
    const FitParameter& fp = spec.parameters[j];
    if (std::isfinite(fp.lower)) problem.SetParameterLowerBound(z.data(), static_cast<int>(j), fp.lower / fp.scale);
    if (std::isfinite(fp.upper)) problem.SetParameterUpperBound(z.data(), static_cast<int>(j), fp.upper / fp.scale);
  }
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = spec.solver.max_iterations;
  o.function_tolerance = spec.solver.function_tolerance;
  o.gradient_tolerance = spec.solver.gradient_tolerance;
  o.parameter_tolerance = spec.solver.parameter_tolerance;
  o.num_threads = 1;  // the parallelism is inside the cost function (the simulations)
  // With bounds Ceres follows each trust-region step by a projected line search that asks for the Jacobian
  // at its trial points: 2P simulations per drop each. The projected step alone keeps the bounds.
  o.max_num_line_search_step_size_iterations = 0;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  CostHistory history(fit.cost_history);
  o.callbacks.push_back(&history);
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
  fit.solver_report = summary.BriefReport();
  fit.iterations = static_cast<int>(summary.iterations.size()) - 1;
  fit.status = summary.termination_type == ceres::CONVERGENCE ? "converged"
               : summary.termination_type == ceres::NO_CONVERGENCE
                   ? "not converged: " + std::to_string(spec.solver.max_iterations) + " iterations (solver.max_iterations)"
                   : "failed: " + summary.message;
  for (std::size_t j = 0; j < P; ++j) fit.value[j] = z[j] * spec.parameters[j].scale;
  {  // the Jacobian at the optimum: Ceres' last one (remembered by the cost function), else made now
    double* jp = jac.data();
    const double* zp = z.data();
    if (!cost->Evaluate(&zp, r.data(), &jp))
      throw std::runtime_error("fit " + name + ": the simulation at the optimum failed (" + cost->lastFailure() + ")");
  }
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(
      jac.data(), static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(P));
  analyse(J, Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(m)), spec, fit);
  fit.simulated = simulatedFrom(r, spec, drops, fit_drops, fit.measured);
  fit.simulations = sims.count() - sims_before;
  fit.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return fit;
}

}  // namespace

bool Calibration::ok() const {
  for (const FitResult& f : fits)
    if (f.status != "converged" || !f.identified) return false;
  return !fits.empty();
}

double differenceStep(const SolverSettings& s, const SimulationSettings& sim) {
  if (s.difference_step > 0.0) return s.difference_step;
  const double noise = sim.integrator != "rk4" ? sim.rtol : 1e-12;  // an adaptive integrator (dopri5, cvode): its tolerance
  return std::clamp(std::cbrt(noise), 1e-6, 1e-2);
}

Calibration calibrate(const StudyDefinition& model, const FitSpec& spec, const analysis::TestData& tests,
                      const Conditions& conditions, const Options& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  Calibration c;
  c.model_path = model.config_path;
  c.tests_path = tests.path;
  c.fit_path = spec.path;
  c.conditions_path = conditions.path;
  c.per_drop = opt.per_drop;
  c.illustrative = tests.illustrative;
  c.threads = opt.threads;
  c.spec = spec;
  c.conditions = conditions;
  for (const std::string& n : conditions.names)
    for (const FitParameter& fp : spec.parameters)
      if (std::find(fp.key_names.begin(), fp.key_names.end(), n) != fp.key_names.end())
        throw ConfigError(conditions.path + ": path " + cfg::inQuotes(n) +
                          ": expected a release condition that the fit does not fit, found a fitted parameter of " + spec.path);
  c.drops = measurements(tests, spec, model.phases, conditions);
  // The definition the simulations use: the model with the fitted parameters, then the conditions, as its
  // "dispersed" columns (constant: executeRun sets the values it is given).
  StudyDefinition def = model;
  def.spec = DispersionSpec{};
  def.spec.path = spec.path;
  const auto addColumn = [&](const std::string& name, const std::vector<KeyStep>& steps, double value) {
    DispersedParameter p;
    p.name = name;
    p.pattern = name;
    p.steps = steps;
    p.config_value = value;
    p.distribution = Constant{value};
    def.spec.parameters.push_back(std::move(p));
  };
  for (const FitParameter& fp : spec.parameters)
    for (std::size_t k = 0; k < fp.key_steps.size(); ++k) addColumn(fp.key_names[k], fp.key_steps[k], fp.model_value);
  for (std::size_t k = 0; k < conditions.names.size(); ++k)
    addColumn(conditions.names[k], conditions.steps[k], conditions.model_values[k]);
  const Simulations sims(def, spec, c.drops, std::max(1, opt.threads));
  const double step = differenceStep(spec.solver, model.view.settings);
  if (opt.per_drop) {
    for (std::size_t d = 0; d < c.drops.size(); ++d) c.fits.push_back(fitOne(c.drops[d].id, {d}, sims, spec, c.drops, step));
  } else {
    std::vector<std::size_t> all(c.drops.size());
    for (std::size_t d = 0; d < all.size(); ++d) all[d] = d;
    c.fits.push_back(fitOne("joint", all, sims, spec, c.drops, step));
  }
  c.simulations = sims.count();
  c.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

}  // namespace ppsim::calib
