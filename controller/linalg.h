#pragma once
/// Small allocation-free linear-algebra helpers on fixed sizes.

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "ur10/types.h"

namespace lyapac::controller {

/// Pseudo-inverse of a symmetric positive semi-definite N×N matrix A by its eigen
/// decomposition, dropping eigenvalues below rel_tol · λ_max (and all of them when λ_max ≤ 0).
/// Returns the number of eigenvalues kept (the numerical rank).
template <int N>
int SymmetricPseudoInverse(const Eigen::Matrix<double, N, N>& A, double rel_tol,
                           Eigen::Matrix<double, N, N>* A_pinv) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> es(A);
  const auto& lambda = es.eigenvalues();
  const double lmax = lambda.cwiseAbs().maxCoeff();
  A_pinv->setZero();
  if (!(lmax > 0.0)) return 0;
  int rank = 0;
  for (int i = 0; i < N; ++i) {
    if (lambda[i] > rel_tol * lmax) {
      A_pinv->noalias() +=
          (1.0 / lambda[i]) * es.eigenvectors().col(i) * es.eigenvectors().col(i).transpose();
      ++rank;
    }
  }
  return rank;
}

/// Moore–Penrose pseudo-inverse of the 3×6 position Jacobian, J⁺ = Jᵀ (J Jᵀ)⁺, with singular
/// values below sqrt(rel_tol)·σ_max dropped. Returns the rank kept.
inline int JacobianPseudoInverse(const Matrix36d& J, double rel_tol, Matrix63d* J_pinv) {
  Matrix3d JJt_pinv;
  const Matrix3d JJt = J * J.transpose();
  const int rank = SymmetricPseudoInverse<3>(JJt, rel_tol, &JJt_pinv);
  J_pinv->noalias() = J.transpose() * JJt_pinv;
  return rank;
}

}  // namespace lyapac::controller
