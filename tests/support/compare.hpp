// Test helpers: a NaN-aware matrix comparison that prints both sides, and named tolerances.
#pragma once
#include <sstream>

#include <Eigen/Dense>
#include <gtest/gtest.h>

namespace ppsim::test {

// Two formulations of the same quantity in double precision: round-off only.
inline constexpr double kRoundoff = 1e-9;

template <typename A, typename B>
::testing::AssertionResult matricesNear(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b, double tol,
                                        bool relative = true) {
  if (a.rows() != b.rows() || a.cols() != b.cols())
    return ::testing::AssertionFailure() << "shapes differ: " << a.rows() << "x" << a.cols() << " vs " << b.rows() << "x"
                                         << b.cols();
  if (!a.allFinite() || !b.allFinite())
    return ::testing::AssertionFailure() << "non-finite entries\nlhs:\n" << a << "\nrhs:\n" << b;
  const double scale = relative ? std::max(1.0, std::max(a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff())) : 1.0;
  const double err = (a - b).cwiseAbs().maxCoeff();
  if (err <= tol * scale) return ::testing::AssertionSuccess();
  Eigen::IOFormat f(Eigen::FullPrecision);
  return ::testing::AssertionFailure() << "max |lhs - rhs| = " << err << " > " << tol << " * " << scale << "\nlhs:\n"
                                       << a.format(f) << "\nrhs:\n"
                                       << b.format(f) << "\ndiff:\n"
                                       << (a - b).format(f);
}

}  // namespace ppsim::test
