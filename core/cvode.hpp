// SUNDIALS CVODE (Hindmarsh et al., ACM TOMS 31 (2005) 363-396; Debian libsundials-dev 6.x) as an Integrator:
// variable-order (1-5) variable-step BDF in Nordsieck form with a Newton corrector, a dense direct linear solver
// and CVODE's difference-quotient Jacobian (n evaluations of f per Jacobian, reused over many steps). BDF is
// A(α)-stable, so a stiff mode (a taut line: ω h ≫ 3, beyond any explicit method's stability boundary) does not
// bound the step; the error control does.
// All SUNDIALS memory is allocated in the constructor; step(), interpolate() and lastErrorNorm() allocate nothing.
#pragma once
#include <exception>
#include <limits>
#include <optional>
#include <string>

#include <Eigen/Dense>

#include "core/integrator.hpp"

// SUNDIALS' opaque types, so that this header does not pull in its C headers.
struct _generic_N_Vector;
struct _generic_SUNMatrix;
struct _generic_SUNLinearSolver;
struct _SUNContext;

namespace ppsim {

struct CvodeOptions {
  // CVODE's local error test: WRMS norm of the estimated local error, weights 1/(rtol·|x_i| + atol), ≤ 1.
  double rtol = 1e-8;
  double atol = 1e-10;
  double h_max = std::numeric_limits<double>::infinity();  // [s]
  int max_order = 5;                                       // BDF order 1..5
  // CVODE's BDF stability-limit detection (CVodeSetStabLimDet): BDF of order 3-5 is only A(α)-stable (α = 86°,
  // 73°, 52°), so a lightly damped stiff mode (an eigenvalue near the imaginary axis) makes a high-order step
  // unstable; the detection lowers the order instead of cutting the step.
  bool stability_limit_detection = true;
  // The Newton systems (I − γJ) δ = r: Eigen's PartialPivLU (vectorised) instead of SUNDIALS' dense LU, whose
  // generic kernels took 43 % of a HCADS run (bench/README.md, "Stiff phases"). Same method (LU, partial pivoting).
  bool eigen_lu = true;
};

class Cvode final : public Integrator {
 public:
  // Throws std::invalid_argument for dim < 1 or options out of range (the message names the field).
  explicit Cvode(int dim, const CvodeOptions& options = {});
  ~Cvode() override;
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;

  // One CVODE step (CV_ONE_STEP) with the stop time t_max (a step never passes it; one that reaches it ends on
  // it exactly). If (t, x) is not the end of the last accepted step, or restart() was called, CVODE is
  // re-initialised there (CVodeReInit: order 1, its own initial step). Throws SimulationError with CVODE's
  // message, t and h when CVODE fails (error test or Newton failing repeatedly, h below round-off); an
  // exception thrown by f is rethrown as is. A non-finite f counts as a recoverable failure (CVODE cuts h).
  double step(OdeFunction& f, double& t, Eigen::VectorXd& x, double t_max) override;
  // CVODE's interpolating polynomial on the last step (CVodeGetDky), plus a linear term that vanishes at the
  // end and makes it exact at the start too (the Nordsieck polynomial meets the previous point only to the
  // Newton tolerance).
  void interpolate(double t, Eigen::VectorXd& out) const override;
  double lastStepStart() const override { return t_old_; }
  double lastStepEnd() const override { return t_new_; }
  void restart() override { reinit_ = true; }
  // WRMS norm of CVODE's estimated local error of the last step with its error weights (its test: ≤ 1).
  std::optional<double> lastErrorNorm() const override;
  long acceptedSteps() const override { return accepted_; }
  long rejectedSteps() const override;               // error-test and Newton failures over the integrator's life
  long evaluations() const { return evaluations_; }  // calls of f.derivative, the Jacobian's included
  long jacobians() const;                            // Jacobian evaluations over the integrator's life
  int order() const override { return opt_.max_order; }

 private:
  static int rhs(double t, _generic_N_Vector* y, _generic_N_Vector* ydot, void* self);
  static int setupLu(_generic_SUNLinearSolver* ls, _generic_SUNMatrix* A);
  static int solveLu(_generic_SUNLinearSolver* ls, _generic_SUNMatrix* A, _generic_N_Vector* x, _generic_N_Vector* b, double tol);
  static void onError(int code, const char* module, const char* function, char* msg, void* self);
  void fail(int flag, double t) const;
  void collectStats();  // adds CVODE's counters to the totals (before CVodeReInit resets them)

  CvodeOptions opt_;
  int dim_;
  _SUNContext* ctx_ = nullptr;
  void* mem_ = nullptr;
  _generic_N_Vector *y_ = nullptr, *dky_ = nullptr, *ewt_ = nullptr, *ele_ = nullptr;
  _generic_SUNMatrix* A_ = nullptr;
  _generic_SUNLinearSolver* ls_ = nullptr;
  OdeFunction* f_ = nullptr;                   // during step()
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_;    // eigen_lu: the factors of the last Newton matrix
  Eigen::VectorXd x_buf_, dx_buf_;             // f's argument and result (OdeFunction takes Eigen vectors)
  Eigen::VectorXd x_old_, x_new_, start_gap_;  // the ends of the last step; x(t_old) − polynomial(t_old)
  std::exception_ptr error_;                   // thrown by f inside CVODE
  std::string message_;                        // CVODE's last error message
  double t_old_ = 0.0, t_new_ = 0.0;
  bool reinit_ = true, has_step_ = false;
  long accepted_ = 0, evaluations_ = 0;
  long rejected_base_ = 0, jacobians_base_ = 0;  // counters of CVODE instances before the last re-init
};

}  // namespace ppsim
