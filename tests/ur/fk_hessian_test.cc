#include "ur/fk_hessian.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "tests/util/eigen_compare.h"
#include "ur/kinematics.h"
#include "ur/model.h"

namespace lyapac::ur {
namespace {

using lyapac::testing::MatricesNear;

std::vector<ur::UrModel> Models() {
  std::vector<ur::UrModel> m = {ur::MakeUr10(), ur::MakeUr10e(),
                                ur::MakeUr10(ur::BaseFrame::kBaseLink)};
  ur::UrModel tool = ur::MakeUr10();
  tool.T_flange_tool.topRightCorner<3, 1>() = Vector3d(0.01, -0.02, 0.1);
  m.push_back(tool);
  return m;
}

// Central differences of the analytic Jacobian: the truncation error of each entry is
// h²/6 · |∂³J/∂q³| and the round-off error about eps · |J| / h. Every derivative of the TCP
// position of a revolute chain is bounded by the reach L (each ∂/∂q_i is a cross product with a
// unit axis), so with h = eps^(1/3) ≈ 6e-6 both terms are ≲ L · 4e-11; with L ≤ 1.6 m
// (UR10 reach 1.3 m plus a 0.1 m tool) a tolerance of 10 · 1.6 · eps^(2/3) ≈ 8e-10 m/rad²
// leaves a factor of ten for the constants.
TEST(FkHessian, MatchesCentralDifferencesOfAnalyticJacobian) {
  const double eps = std::numeric_limits<double>::epsilon();
  const double h = std::cbrt(eps);
  const double tol = 10.0 * 1.6 * std::pow(eps, 2.0 / 3.0);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  for (const ur::UrModel& model : Models()) {
    ur::Ur10Data data(model), dp(model), dm(model);
    for (int trial = 0; trial < 50; ++trial) {
      Vector6d q;
      for (int i = 0; i < 6; ++i) q[i] = u(rng);
      ur::ComputeKinematics(model, q, &data);
      std::array<Matrix6d, 3> H;
      ComputePositionHessian(data, &H);
      for (int j = 0; j < 6; ++j) {
        Vector6d qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        ur::ComputeKinematics(model, qp, &dp);
        ur::ComputeKinematics(model, qm, &dm);
        const Matrix36d dJ = (dp.J_position - dm.J_position) / (2.0 * h);  // ∂J/∂q_j
        for (int a = 0; a < 3; ++a) {
          // Column j of H[a] is ∂(row a of J)/∂q_j.
          ASSERT_TRUE(MatricesNear(H[a].col(j), dJ.row(a).transpose(), tol))
              << "model " << ur::ToString(model.type) << " trial " << trial << " a=" << a
              << " j=" << j;
        }
      }
    }
  }
}

TEST(FkHessian, IsSymmetricAndWeightedFormMatchesTensorContraction) {
  const ur::UrModel model = ur::MakeUr10();
  ur::Ur10Data data(model);
  Vector6d q;
  q << 0.3, -1.2, 1.5, -1.0, -1.2, 0.4;
  ur::ComputeKinematics(model, q, &data);
  std::array<Matrix6d, 3> H;
  ComputePositionHessian(data, &H);
  const Vector3d w(0.7, -1.3, 2.1);
  Matrix6d H_w;
  ComputeWeightedPositionHessian(data, w, &H_w);
  const Matrix6d contraction = w[0] * H[0] + w[1] * H[1] + w[2] * H[2];
  // Same products summed in a different order: a few ulps of |w|·L.
  EXPECT_TRUE(MatricesNear(H_w, contraction, 1e-14));
  for (int a = 0; a < 3; ++a) EXPECT_TRUE(MatricesNear(H[a], H[a].transpose(), 0.0));
  // A pure rotation about z_i of the tool point has
  // ∂²p/∂q_i² = z_i × (z_i × r_i) = −(r_i − (z_i·r_i) z_i): minus the radial vector.
  for (int i = 0; i < 6; ++i) {
    const Vector3d z = data.R_Bi[i].col(2);
    const Vector3d r = data.p_BE - data.p_Bi[i];
    const Vector3d expected = -(r - z.dot(r) * z);
    EXPECT_TRUE(MatricesNear(Vector3d(H[0](i, i), H[1](i, i), H[2](i, i)), expected, 1e-14));
  }
}

// σ_min(J_pos) by SVD, the reference for the gradient below.
double SigmaMinBySvd(const ur::UrModel& model, const Vector6d& q) {
  ur::Ur10Data data(model);
  ur::ComputeKinematics(model, q, &data);
  Eigen::JacobiSVD<Eigen::Matrix<double, 3, 6>> svd(data.J_position);
  return svd.singularValues()[2];
}

// ∇σ_min against central differences of the SVD's σ_min: step h = 1e-6 rad, so the truncation
// error is O(h² |σ‴|) ≈ 1e-12 and the rounding error ≈ ε σ / h ≈ 1e-10; the tolerance 1e-7
// m/rad² is far above both and far below the gradients (≈ 0.1–1). States whose two smallest
// eigenvalues of J Jᵀ are within 1e-3 of each other are skipped (σ_min is not smooth there).
TEST(FkHessian, SigmaMinGradientMatchesCentralDifferences) {
  std::mt19937_64 rng(20261224);
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  int checked = 0;
  for (const ur::UrModel& model : {ur::MakeUr10(), ur::MakeUr10e(), ur::ModelByName("ur5e")}) {
    ur::Ur10Data data(model);
    for (int n = 0; n < 200; ++n) {
      Vector6d q;
      for (int i = 0; i < 6; ++i) q[i] = u(rng);
      ur::ComputeKinematics(model, q, &data);
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(data.J_position *
                                                        data.J_position.transpose());
      if (es.eigenvalues()[1] - es.eigenvalues()[0] < 1e-3) continue;
      Vector6d grad;
      const double sigma = PositionSigmaMinGradient(data, &grad);
      EXPECT_NEAR(sigma, SigmaMinBySvd(model, q), 1e-12);
      const double h = 1e-6;
      for (int i = 0; i < 6; ++i) {
        Vector6d qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        const double fd = (SigmaMinBySvd(model, qp) - SigmaMinBySvd(model, qm)) / (2.0 * h);
        EXPECT_NEAR(grad[i], fd, 1e-7) << "joint " << i + 1 << " at n = " << n;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);  // of 600 draws, nearly all have a simple smallest eigenvalue
}

}  // namespace
}  // namespace lyapac::ur
