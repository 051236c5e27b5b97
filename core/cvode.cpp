#include "core/cvode.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "core/errors.hpp"

namespace ppsim {

namespace {

Eigen::Map<Eigen::VectorXd> view(N_Vector v, int n) { return {N_VGetArrayPointer(v), n}; }

void check(bool ok, const char* what) {
  if (!ok) throw std::runtime_error(std::string("Cvode: SUNDIALS could not ") + what);
}

}  // namespace

Cvode::Cvode(int dim, const CvodeOptions& options)
    : opt_(options), dim_(dim), lu_(dim), x_buf_(dim), dx_buf_(dim), x_old_(dim), x_new_(dim), start_gap_(dim) {
  if (dim < 1) throw std::invalid_argument("Cvode: expected dim >= 1, found " + std::to_string(dim));
  if (!(opt_.rtol > 0.0)) throw std::invalid_argument("Cvode: expected rtol > 0");
  if (!(opt_.atol > 0.0)) throw std::invalid_argument("Cvode: expected atol > 0");
  if (!(opt_.h_max > 0.0)) throw std::invalid_argument("Cvode: expected h_max > 0");
  if (opt_.max_order < 1 || opt_.max_order > 5) throw std::invalid_argument("Cvode: expected max_order in 1..5");
  check(SUNContext_Create(nullptr, &ctx_) == 0, "create a context");
  y_ = N_VNew_Serial(dim, ctx_);
  dky_ = N_VMake_Serial(dim, start_gap_.data(), ctx_);  // not owning: it points at the caller's buffer
  ewt_ = N_VNew_Serial(dim, ctx_);
  ele_ = N_VNew_Serial(dim, ctx_);
  check(y_ && dky_ && ewt_ && ele_, "allocate its vectors");
  N_VConst(0.0, y_);
  mem_ = CVodeCreate(CV_BDF, ctx_);
  check(mem_ != nullptr, "create CVODE");
  check(CVodeSetErrHandlerFn(mem_, &Cvode::onError, this) == CV_SUCCESS, "set the error handler");
  check(CVodeInit(mem_, &Cvode::rhs, 0.0, y_) == CV_SUCCESS, "initialise CVODE");
  check(CVodeSetUserData(mem_, this) == CV_SUCCESS, "set its user data");
  check(CVodeSStolerances(mem_, opt_.rtol, opt_.atol) == CV_SUCCESS, "set the tolerances");
  check(CVodeSetMaxOrd(mem_, opt_.max_order) == CV_SUCCESS, "set the order");
  check(CVodeSetStabLimDet(mem_, opt_.stability_limit_detection ? SUNTRUE : SUNFALSE) == CV_SUCCESS,
        "set the stability-limit detection");
  if (std::isfinite(opt_.h_max)) check(CVodeSetMaxStep(mem_, opt_.h_max) == CV_SUCCESS, "set the largest step");
  check(CVodeSetMaxNumSteps(mem_, -1) == CV_SUCCESS, "lift the step limit");  // one step per call: no limit
  A_ = SUNDenseMatrix(dim, dim, ctx_);
  if (opt_.eigen_lu) {
    ls_ = SUNLinSolNewEmpty(ctx_);
    if (ls_) {
      ls_->content = this;
      ls_->ops->gettype = [](SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; };
      ls_->ops->getid = [](SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; };
      ls_->ops->setup = &Cvode::setupLu;
      ls_->ops->solve = &Cvode::solveLu;
    }
  } else {
    ls_ = SUNLinSol_Dense(y_, A_, ctx_);
  }
  check(A_ && ls_, "allocate the dense linear solver");
  // No Jacobian function: CVODE's difference quotients (cvLsDenseDQJac), one evaluation of f per column.
  check(CVodeSetLinearSolver(mem_, ls_, A_) == CV_SUCCESS, "attach the linear solver");
  message_.reserve(256);
}

Cvode::~Cvode() {
  CVodeFree(&mem_);
  if (opt_.eigen_lu) {
    if (ls_) SUNLinSolFreeEmpty(ls_);
  } else {
    SUNLinSolFree(ls_);
  }
  SUNMatDestroy(A_);
  for (N_Vector v : {y_, dky_, ewt_, ele_}) N_VDestroy(v);
  SUNContext_Free(&ctx_);
}

int Cvode::rhs(double t, N_Vector y, N_Vector ydot, void* user) {
  auto& self = *static_cast<Cvode*>(user);
  self.x_buf_ = view(y, self.dim_);
  ++self.evaluations_;
  try {
    self.f_->derivative(t, self.x_buf_, self.dx_buf_);
  } catch (...) {
    self.error_ = std::current_exception();
    return -1;  // unrecoverable: CVode returns, step() rethrows
  }
  if (!self.dx_buf_.allFinite()) return 1;  // recoverable: CVODE retries with a smaller step
  view(ydot, self.dim_) = self.dx_buf_;
  return 0;
}

int Cvode::setupLu(SUNLinearSolver ls, SUNMatrix A) {
  auto& self = *static_cast<Cvode*>(ls->content);
  const int n = self.dim_;
  self.lu_.compute(Eigen::Map<const Eigen::MatrixXd>(SUNDenseMatrix_Data(A), n, n));  // column-major, like Eigen
  // A zero pivot: recoverable, CVODE retries with a smaller step (as SUNDIALS' own dense LU reports it).
  return (self.lu_.matrixLU().diagonal().array() == 0.0).any() ? SUNLS_LUFACT_FAIL : SUNLS_SUCCESS;
}

int Cvode::solveLu(SUNLinearSolver ls, SUNMatrix, N_Vector x, N_Vector b, double) {
  auto& self = *static_cast<Cvode*>(ls->content);
  view(x, self.dim_) = self.lu_.solve(view(b, self.dim_));
  return SUNLS_SUCCESS;
}

void Cvode::onError(int code, const char* module, const char* function, char* msg, void* user) {
  auto& self = *static_cast<Cvode*>(user);
  if (code < 0) self.message_.assign(module).append(" ").append(function).append(": ").append(msg);
}

void Cvode::fail(int flag, double t) const {
  double h = 0.0;
  CVodeGetCurrentStep(mem_, &h);
  std::ostringstream s;
  s << "Cvode: CVODE failed (flag " << flag << ") at t = " << t << " s with h = " << h << " s";
  if (!message_.empty()) s << ": " << message_;
  throw SimulationError(s.str());
}

void Cvode::collectStats() {
  long etf = 0, ncf = 0, nje = 0;
  CVodeGetNumErrTestFails(mem_, &etf);
  CVodeGetNumNonlinSolvConvFails(mem_, &ncf);
  CVodeGetNumJacEvals(mem_, &nje);
  rejected_base_ += etf + ncf;
  jacobians_base_ += nje;
}

double Cvode::step(OdeFunction& f, double& t, Eigen::VectorXd& x, double t_max) {
  if (!(t_max > t)) throw std::invalid_argument("Cvode::step: expected t_max > t");
  f_ = &f;
  error_ = nullptr;
  message_.clear();
  if (reinit_ || !has_step_ || t != t_new_ || x != x_new_) {
    collectStats();
    view(y_, dim_) = x;
    if (CVodeReInit(mem_, t, y_) != CV_SUCCESS) fail(-1, t);
    reinit_ = false;
  }
  CVodeSetStopTime(mem_, t_max);
  x_old_ = x;
  double t_ret = t;
  const int flag = CVode(mem_, t_max, y_, &t_ret, CV_ONE_STEP);
  f_ = nullptr;
  if (error_) std::rethrow_exception(error_);
  if (flag < 0) fail(flag, t);
  if (flag == CV_TSTOP_RETURN) t_ret = t_max;
  const double t_start = t;
  t_old_ = t_start;
  t_new_ = t_ret;
  x = view(y_, dim_);
  x_new_ = x;
  t = t_ret;
  has_step_ = true;
  ++accepted_;
  // The polynomial's miss at the step's start, removed linearly by interpolate().
  N_VSetArrayPointer_Serial(start_gap_.data(), dky_);
  if (CVodeGetDky(mem_, t_old_, 0, dky_) != CV_SUCCESS) fail(-2, t_old_);
  start_gap_ = x_old_ - start_gap_;
  return t_new_ - t_start;
}

void Cvode::interpolate(double t, Eigen::VectorXd& out) const {
  if (!has_step_) throw std::logic_error("Cvode::interpolate before the first step");
  N_VSetArrayPointer_Serial(out.data(), dky_);
  const int flag = CVodeGetDky(mem_, t, 0, dky_);
  if (flag != CV_SUCCESS) fail(flag, t);
  const double w = (t_new_ - t) / (t_new_ - t_old_);
  out += w * start_gap_;
}

std::optional<double> Cvode::lastErrorNorm() const {
  if (!has_step_) return std::nullopt;
  if (CVodeGetErrWeights(mem_, ewt_) != CV_SUCCESS || CVodeGetEstLocalErrors(mem_, ele_) != CV_SUCCESS) return std::nullopt;
  return N_VWrmsNorm(ele_, ewt_);
}

long Cvode::rejectedSteps() const {
  long etf = 0, ncf = 0;
  CVodeGetNumErrTestFails(mem_, &etf);
  CVodeGetNumNonlinSolvConvFails(mem_, &ncf);
  return rejected_base_ + etf + ncf;
}

long Cvode::jacobians() const {
  long nje = 0;
  CVodeGetNumJacEvals(mem_, &nje);
  return jacobians_base_ + nje;
}

}  // namespace ppsim
