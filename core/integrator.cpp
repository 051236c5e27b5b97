#include "core/integrator.hpp"

#include <stdexcept>

namespace ppsim {

Rk4::Rk4(int dim, double h) : h_(h), k2_(dim), k3_(dim), k4_(dim), tmp_(dim), x_old_(dim), f_old_(dim), x_new_(dim), f_new_(dim) {
  if (!(h > 0.0)) throw std::invalid_argument("Rk4: expected a step h > 0, found " + std::to_string(h));
}

double Rk4::step(OdeFunction& f, double& t, Eigen::VectorXd& x, double t_max) {
  if (!(t_max > t)) throw std::invalid_argument("Rk4::step: expected t_max > t");
  const bool lands = t_max - t <= h_ * (1.0 + 1e-9);
  const double h = lands ? t_max - t : h_;
  // FSAL: ẋ at the end of the last step is this step's first stage if the caller continues from there.
  if (has_end_derivative_ && t == t_new_ && x == x_new_) {
    f_old_.swap(f_new_);
  } else {
    f.derivative(t, x, f_old_);
  }
  const Eigen::VectorXd& k1 = f_old_;
  x_old_ = x;
  t_old_ = t;
  tmp_ = x + (0.5 * h) * k1;
  f.derivative(t + 0.5 * h, tmp_, k2_);
  tmp_ = x + (0.5 * h) * k2_;
  f.derivative(t + 0.5 * h, tmp_, k3_);
  tmp_ = x + h * k3_;
  f.derivative(t + h, tmp_, k4_);
  x += (h / 6.0) * (k1 + 2.0 * k2_ + 2.0 * k3_ + k4_);
  t = lands ? t_max : t + h;
  t_new_ = t;
  x_new_ = x;
  f.derivative(t_new_, x_new_, f_new_);  // the interpolant's end slope, and the next step's first stage
  has_end_derivative_ = true;
  ++accepted_;
  return h;
}

void Rk4::interpolate(double t, Eigen::VectorXd& out) const {
  // Cubic Hermite on (x, ẋ) at both ends of the step.
  const double h = t_new_ - t_old_, th = (t - t_old_) / h;
  const double h00 = (1 + 2 * th) * (1 - th) * (1 - th), h10 = th * (1 - th) * (1 - th);
  const double h01 = th * th * (3 - 2 * th), h11 = th * th * (th - 1);
  out = h00 * x_old_ + (h10 * h) * f_old_ + h01 * x_new_ + (h11 * h) * f_new_;
}

std::unique_ptr<Integrator> makeIntegrator(const std::string& name, int dim, double h) {
  if (name == "rk4") return std::make_unique<Rk4>(dim, h);
  throw std::invalid_argument("unknown integrator '" + name + "' (known: rk4)");
}

}  // namespace ppsim
