// Small helpers for the 3 × 3 mass tensors of the real bodies (inertia, apparent mass), shared by the
// solvers (dynamics.cpp) and the apparent mass's velocity terms (apparent_mass.cpp).
#pragma once
#include "core/math.hpp"

namespace ppsim {

// Exact tests, so that bodies without rotational inertia or apparent mass skip their 3 × 3 products. The
// tensors are symmetric positive semi-definite (Model::finalize), so |m_ij| ≤ √(m_ii m_jj): a zero diagonal
// means a zero tensor.
inline bool isZeroTensor(const Matrix3d& m) { return m(0, 0) == 0.0 && m(1, 1) == 0.0 && m(2, 2) == 0.0; }
inline bool isDiagonalTensor(const Matrix3d& m) {
  return m(0, 1) == 0.0 && m(0, 2) == 0.0 && m(1, 0) == 0.0 && m(1, 2) == 0.0 && m(2, 0) == 0.0 && m(2, 1) == 0.0;
}

// R J Rᵀ: a body-axes tensor in global axes.
inline Matrix3d rotateTensor(const Matrix3d& R, const Matrix3d& J) {
  if (isDiagonalTensor(J)) return R * J.diagonal().asDiagonal() * R.transpose();
  return R * J * R.transpose();
}

}  // namespace ppsim
