#include "core/dopri5.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "core/errors.hpp"

namespace ppsim {

namespace {

// Dormand–Prince 5(4), Hairer-Nørsett-Wanner Table 5.2 (dopri5.f, CDOPRI).
constexpr double C2 = 1.0 / 5, C3 = 3.0 / 10, C4 = 4.0 / 5, C5 = 8.0 / 9;
constexpr double A21 = 1.0 / 5;
constexpr double A31 = 3.0 / 40, A32 = 9.0 / 40;
constexpr double A41 = 44.0 / 45, A42 = -56.0 / 15, A43 = 32.0 / 9;
constexpr double A51 = 19372.0 / 6561, A52 = -25360.0 / 2187, A53 = 64448.0 / 6561, A54 = -212.0 / 729;
constexpr double A61 = 9017.0 / 3168, A62 = -355.0 / 33, A63 = 46732.0 / 5247, A64 = 49.0 / 176, A65 = -5103.0 / 18656;
// The 5th-order weights b_i = a_7i (FSAL: stage 7 is at (t + h, x_new)); b_2 = b_7 = 0.
constexpr double A71 = 35.0 / 384, A73 = 500.0 / 1113, A74 = 125.0 / 192, A75 = -2187.0 / 6784, A76 = 11.0 / 84;
// Error weights e_i = b_i − b̂_i (5th minus embedded 4th order); e_2 = 0.
constexpr double E1 = 71.0 / 57600, E3 = -71.0 / 16695, E4 = 71.0 / 1920, E5 = -17253.0 / 339200, E6 = 22.0 / 525, E7 = -1.0 / 40;
// Continuous extension (Hairer's dense output of order 4, dopri5.f CONTD5); d_2 = 0.
constexpr double D1 = -12715105075.0 / 11282082432, D3 = 87487479700.0 / 32700410799, D4 = -10690763975.0 / 1880347072,
                 D5 = 701980252875.0 / 199316789632, D6 = -1453857185.0 / 822651844, D7 = 69997945.0 / 29380423;

struct StageBuffers {
  const Eigen::VectorXd& k1;
  Eigen::VectorXd &k2, &k3, &k4, &k5, &k6, &tmp;
};

// Stages 2-6 from k1 = f(t, x), and the 5th-order solution into x5 (x5 must not alias x).
void computeStages2To6(OdeFunction& f, double t, const Eigen::VectorXd& x, double h, StageBuffers s, Eigen::VectorXd& x5) {
  s.tmp = x + (h * A21) * s.k1;
  f.derivative(t + C2 * h, s.tmp, s.k2);
  s.tmp = x + h * (A31 * s.k1 + A32 * s.k2);
  f.derivative(t + C3 * h, s.tmp, s.k3);
  s.tmp = x + h * (A41 * s.k1 + A42 * s.k2 + A43 * s.k3);
  f.derivative(t + C4 * h, s.tmp, s.k4);
  s.tmp = x + h * (A51 * s.k1 + A52 * s.k2 + A53 * s.k3 + A54 * s.k4);
  f.derivative(t + C5 * h, s.tmp, s.k5);
  s.tmp = x + h * (A61 * s.k1 + A62 * s.k2 + A63 * s.k3 + A64 * s.k4 + A65 * s.k5);
  f.derivative(t + h, s.tmp, s.k6);
  x5 = x + h * (A71 * s.k1 + A73 * s.k3 + A74 * s.k4 + A75 * s.k5 + A76 * s.k6);
}

// Lets the step that lands on t_max exceed h_max by round-off.
constexpr double kRoundoffSlack = 64 * std::numeric_limits<double>::epsilon();

std::string formatNumber(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

std::string describeStep(double t, double h) { return "at t = " + formatNumber(t) + " s (step h = " + formatNumber(h) + " s)"; }

void require(bool ok, const char* field, const char* expected, double found) {
  if (ok) return;
  std::ostringstream os;
  os << "Dopri5Options." << field << ": expected " << expected << ", found " << found;
  throw std::invalid_argument(os.str());
}

}  // namespace

Dopri5::Dopri5(int dim, const Dopri5Options& options) : opt_(options) {
  if (dim < 1) throw std::invalid_argument("Dopri5: expected a system dimension >= 1, found " + std::to_string(dim));
  require(opt_.rtol >= 0.0, "rtol", ">= 0", opt_.rtol);
  require(opt_.atol > 0.0, "atol", "> 0 (a zero component would divide by zero)", opt_.atol);
  require(opt_.h_init >= 0.0 && std::isfinite(opt_.h_init), "h_init", "finite and >= 0 (0 = automatic)", opt_.h_init);
  require(opt_.h_min > 0.0, "h_min", "> 0", opt_.h_min);
  require(opt_.h_max >= opt_.h_min, "h_max", ">= h_min", opt_.h_max);
  require(opt_.max_steps > 0, "max_steps", "> 0", static_cast<double>(opt_.max_steps));
  require(opt_.safety > 0.0 && opt_.safety < 1.0, "safety", "in (0, 1)", opt_.safety);
  require(opt_.fac_min > 0.0 && opt_.fac_min < 1.0, "fac_min", "in (0, 1)", opt_.fac_min);
  require(opt_.fac_max > 1.0, "fac_max", "> 1", opt_.fac_max);
  require(opt_.beta >= 0.0 && opt_.beta <= 0.2, "beta", "in [0, 0.2] (Hairer: stable PI control)", opt_.beta);
  require(opt_.event_tol > 0.0, "event_tol", "> 0", opt_.event_tol);
  for (Eigen::VectorXd* v :
       {&k1_, &k2_, &k3_, &k4_, &k5_, &k6_, &k7_, &tmp_, &x_trial_, &x_new_, &r1_, &r2_, &r3_, &r4_, &r5_, &event_x_})
    v->setZero(dim);
}

// Hairer's starting step (dopri5.f HINIT, Solving ODE I §II.4): h0 = 0.01·‖x‖/‖f‖, one explicit Euler
// step to estimate ‖x''‖, then h = min(100·h0, (0.01 / max(‖x''‖, ‖f‖))^(1/5), h_max).
double Dopri5::initialStep(OdeFunction& f, double t, const Eigen::VectorXd& x, double t_max) {
  auto rms = [&](const auto& v) { return std::sqrt((v.array() / (opt_.atol + opt_.rtol * x.array().abs())).square().mean()); };
  const double dnf = rms(k1_), dny = rms(x);
  double h = (dnf <= 1e-5 || dny <= 1e-5) ? 1e-6 : 0.01 * dny / dnf;
  h = std::min({h, opt_.h_max, t_max - t});
  tmp_ = x + h * k1_;
  f.derivative(t + h, tmp_, k2_);
  ++evaluations_;
  const double der2 = rms(k2_ - k1_) / h;
  const double der12 = std::max(std::abs(der2), dnf);
  const double h1 = der12 <= 1e-15 ? std::max(1e-6, h * 1e-3) : std::pow(0.01 / der12, 1.0 / order());
  return std::min({100.0 * h, h1, opt_.h_max});
}

void Dopri5::refreshLastStage(OdeFunction& f) {
  if (!has_step_) return;
  f.derivative(t_new_, x_new_, k1_);
  ++evaluations_;
}

double Dopri5::step(OdeFunction& f, double& t, Eigen::VectorXd& x, double t_max) {
  if (x.size() != k1_.size())
    throw std::invalid_argument("Dopri5::step: expected a state of size " + std::to_string(k1_.size()) + ", found " +
                                std::to_string(x.size()));
  if (!(t_max > t)) throw std::invalid_argument("Dopri5::step: expected t_max > t, " + describeStep(t, t_max - t));
  // FSAL: k1_ already holds f(t_new, x_new) if the caller continues from the last accepted step.
  if (restart_pending_ || !(has_step_ && t == t_new_ && x == x_new_)) {
    restart_pending_ = false;
    f.derivative(t, x, k1_);
    ++evaluations_;
    h_ = restart_h_ > 0.0 ? restart_h_ : opt_.h_init > 0.0 ? opt_.h_init : initialStep(f, t, x, t_max);
    restart_h_ = 0.0;
    err_old_ = 1e-4;
  }
  const double expo = 1.0 / order() - 0.75 * opt_.beta;  // dopri5.f EXPO1
  bool after_rejection = false, last_trial_finite = true;
  for (;;) {
    if (accepted_ + rejected_ >= opt_.max_steps)
      throw SimulationError("Dopri5: more than max_steps = " + std::to_string(opt_.max_steps) + " steps " + describeStep(t, h_));
    double h = std::min(h_, opt_.h_max);
    const double h_ctrl = h;  // the controller's step, before a cut to t_max
    bool last = false;
    // dopri5.f: stretch the step by up to 1 % to land on t_max, but not beyond h_max (to round-off).
    if (t + 1.01 * h >= t_max && t_max - t <= opt_.h_max * (1.0 + kRoundoffSlack)) {
      h = t_max - t;
      last = true;
    }
    // The final step to t_max may legitimately be shorter than h_min.
    if ((h < opt_.h_min && !last) || t + h == t)
      throw SimulationError("Dopri5: step size below h_min = " + formatNumber(opt_.h_min) + " s (or the resolution of t) " +
                            describeStep(t, h) + (last_trial_finite ? "" : "; the last trial state was not finite") +
                            "; the solution may blow up or the problem be too stiff");
    computeStages2To6(f, t, x, h, {k1_, k2_, k3_, k4_, k5_, k6_, tmp_}, x_trial_);
    f.derivative(t + h, x_trial_, k7_);
    evaluations_ += 6;
    // Solving ODE I Eqs. (4.10)-(4.11): the scaled RMS norm of the embedded error estimate.
    tmp_ = h * (E1 * k1_ + E3 * k3_ + E4 * k4_ + E5 * k5_ + E6 * k6_ + E7 * k7_);
    const auto scale = opt_.atol + opt_.rtol * x.array().abs().max(x_trial_.array().abs());
    const double err = std::sqrt((tmp_.array() / scale).square().mean());
    const bool finite = std::isfinite(err) && x_trial_.allFinite() && k7_.allFinite();
    last_trial_finite = finite;
    if (finite && err <= 1.0) {
      // Solving ODE I Eq. (4.13), with the PI term of Solving ODE II §IV.2: safety · err^(−expo) · err_old^β.
      const double fac = opt_.safety * std::pow(err_old_, opt_.beta) / std::pow(err, expo);
      const double fac_max = after_rejection ? 1.0 : opt_.fac_max;
      h_ = h * std::clamp(fac, opt_.fac_min, fac_max);
      // A step cut short to land on t_max (a time trigger, an event bound) says little about the step the error
      // allows: the controller keeps the step it had proposed (as CVODE keeps its step across a stop time).
      if (last && h < h_ctrl) h_ = std::max(h_, h_ctrl);
      err_old_ = std::max(err, 1e-4);
      err_last_ = err;
      // Continuous extension x(t_old + θh) = r1 + θ(r2 + (1−θ)(r3 + θ(r4 + (1−θ) r5))) (dopri5.f CONTD5).
      r1_ = x;
      r2_ = x_trial_ - x;
      r3_ = h * k1_ - r2_;
      r4_ = r2_ - h * k7_ - r3_;
      r5_ = h * (D1 * k1_ + D3 * k3_ + D4 * k4_ + D5 * k5_ + D6 * k6_ + D7 * k7_);
      t_old_ = t;
      t_new_ = last ? t_max : t + h;
      h_last_ = h;
      x_new_.swap(x_trial_);
      k1_.swap(k7_);  // FSAL
      has_step_ = true;
      ++accepted_;
      x = x_new_;
      t = t_new_;
      return h;
    }
    ++rejected_;
    after_rejection = true;
    // Rejected (dopri5.f): shrink by safety · err^(−expo), at most by fac_min (also for a non-finite trial).
    const double fac = finite ? std::max(opt_.fac_min, opt_.safety / std::pow(err, expo)) : opt_.fac_min;
    h_ = h * std::min(fac, 1.0);
  }
}

void Dopri5::denseOutput(double t, Eigen::VectorXd& out) const {
  if (!has_step_) throw std::logic_error("Dopri5::denseOutput: no accepted step yet");
  const double theta = (t - t_old_) / h_last_, theta1 = 1.0 - theta;
  out = r1_ + theta * (r2_ + theta1 * (r3_ + theta * (r4_ + theta1 * r5_)));
}

std::optional<double> Dopri5::locateEvent(const EventFunction& g, double g_at_start, int samples) const {
  if (!has_step_) throw std::logic_error("Dopri5::locateEvent: no accepted step yet");
  if (samples < 1) throw std::invalid_argument("Dopri5::locateEvent: expected samples >= 1, found " + std::to_string(samples));
  auto gAt = [&](double s) {
    denseOutput(s, event_x_);
    return g(s, event_x_);
  };
  double ta = t_old_, ga = g_at_start;
  for (int k = 1; k <= samples; ++k) {
    const double tb = k == samples ? t_new_ : t_old_ + h_last_ * k / samples;
    const double gb = k == samples ? g(t_new_, x_new_) : gAt(tb);
    if (ga == 0.0 || std::isnan(ga) || std::isnan(gb) || (gb != 0.0 && (gb < 0.0) == (ga < 0.0))) {
      ta = tb;
      ga = gb;
      continue;
    }
    if (gb == 0.0) return tb;
    const double tol = std::max(opt_.event_tol, 8.0 * std::numeric_limits<double>::epsilon() * std::abs(tb));
    return locateCrossing(gAt, ta, ga, tb, gb, tol);
  }
  return std::nullopt;
}

Dopri5Fixed::Dopri5Fixed(int dim) : k1_(dim), k2_(dim), k3_(dim), k4_(dim), k5_(dim), k6_(dim), tmp_(dim) {}

void Dopri5Fixed::step(OdeFunction& f, double& t, Eigen::VectorXd& x, double h) {
  f.derivative(t, x, k1_);
  computeStages2To6(f, t, x, h, {k1_, k2_, k3_, k4_, k5_, k6_, tmp_}, tmp_);
  x = tmp_;
  t += h;
}

}  // namespace ppsim
