#pragma once
/// Matrix comparison for GoogleTest that reports the worst entry.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <sstream>
#include <string>

namespace lyapac::testing {

enum class Tolerance { kAbsolute, kRelative };

/// Passes when every entry satisfies |a - b| <= tol (absolute) or
/// |a - b| <= tol * max(1, |b|) (relative).
template <typename DerivedA, typename DerivedB>
::testing::AssertionResult MatricesNear(const Eigen::MatrixBase<DerivedA>& a,
                                        const Eigen::MatrixBase<DerivedB>& b, double tol,
                                        Tolerance kind = Tolerance::kAbsolute) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << "size mismatch: " << a.rows() << "x" << a.cols()
                                         << " vs " << b.rows() << "x" << b.cols();
  }
  double worst = -1.0;
  Eigen::Index wi = 0, wj = 0;
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    for (Eigen::Index j = 0; j < a.cols(); ++j) {
      double diff = std::abs(a(i, j) - b(i, j));
      if (kind == Tolerance::kRelative) diff /= std::max(1.0, std::abs(b(i, j)));
      if (!(diff <= worst) || std::isnan(diff)) {
        if (std::isnan(diff) || diff > worst) {
          worst = std::isnan(diff) ? INFINITY : diff;
          wi = i;
          wj = j;
        }
      }
    }
  }
  if (worst <= tol) return ::testing::AssertionSuccess();
  std::ostringstream os;
  os.precision(17);
  os << "worst entry (" << wi << "," << wj << "): " << a(wi, wj) << " vs " << b(wi, wj)
     << ", error " << worst << " > tolerance " << tol;
  return ::testing::AssertionFailure() << os.str();
}

/// Relative error of two matrices in Frobenius norm: ‖a − b‖ / max(‖b‖, floor).
template <typename DerivedA, typename DerivedB>
double RelativeError(const Eigen::MatrixBase<DerivedA>& a, const Eigen::MatrixBase<DerivedB>& b,
                     double floor = 1e-300) {
  return (a - b).norm() / std::max(b.norm(), floor);
}

}  // namespace lyapac::testing
