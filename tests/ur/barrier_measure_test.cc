// The barrier measure h = 1/tr((J Jᵀ)⁻¹) (ur/barrier_measure.h): its relation to σ_min, its
// gradient and the position's third derivatives against differences, and the anchors of
// docs/studies/issue-27-barrier (computed there independently, in Python).
#include "ur/barrier_measure.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "ur/fk_hessian.h"
#include "ur/kinematics.h"
#include "ur/model.h"

namespace lyapac::ur {
namespace {

std::vector<UrModel> Models() {
  std::vector<UrModel> m = {MakeUr10(), MakeUr10e(), MakeModel(ModelType::kUr5e),
                            MakeUr10(BaseFrame::kBaseLink)};
  UrModel tool = MakeUr10();
  tool.T_flange_tool.topRightCorner<3, 1>() = Vector3d(0.01, -0.02, 0.1);
  m.push_back(tool);
  return m;
}

double SigmaMin(const Matrix36d& J) { return Eigen::JacobiSVD<Matrix36d>(J).singularValues()[2]; }

// A uniformly drawn configuration, every joint in [−π, π].
Vector6d RandomQ(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  Vector6d q;
  for (int i = 0; i < 6; ++i) q[i] = u(*rng);
  return q;
}

// The kinematics at q ± step e_i into *plus and *minus (central differences).
void KinematicsAround(const UrModel& model, const Vector6d& q, int i, double step, Ur10Data* plus,
                      Ur10Data* minus) {
  Vector6d qp = q, qm = q;
  qp[i] += step;
  qm[i] -= step;
  ComputeKinematics(model, qp, plus);
  ComputeKinematics(model, qm, minus);
}

TEST(BarrierMeasure, BoundsSigmaMinSquaredAndEqualsDetOverE2) {
  std::mt19937_64 rng(7);
  for (const UrModel& model : Models()) {
    Ur10Data data(model);
    int checked = 0;
    for (int trial = 0; trial < 2000; ++trial) {
      const Vector6d q = RandomQ(&rng);
      ComputeKinematics(model, q, &data);
      const double s = SigmaMin(data.J_position);
      // The relative checks below need M well conditioned: σ_min ≥ 0.01 keeps cond(M) below
      // (1.6 m / 0.01 m)² ≈ 2.6e4, so the inverse's and the determinant's relative errors stay
      // below 1e-11.
      if (s < 1e-2) continue;
      ++checked;
      const double h = BarrierMeasure(data);
      // h ≤ σ_min² ≤ 3h, to the SVD's and the inverse's rounding (relative 1e-12).
      EXPECT_LE(h, s * s * (1 + 1e-12)) << "trial " << trial;
      EXPECT_LE(s * s, 3.0 * h * (1 + 1e-12)) << "trial " << trial;
      const Matrix3d M = data.J_position * data.J_position.transpose();
      const double e2 = 0.5 * (M.trace() * M.trace() - (M * M).trace());
      EXPECT_NEAR(h, M.determinant() / e2, 1e-9 * h) << "trial " << trial;
    }
    EXPECT_GT(checked, 1700);
  }
}

// Central differences of h: truncation h_q²/6 |∂³h| and round-off eps |h| / h_q; with
// h_q = 1e-6 and |∂³h| of order 10 near σ_min ≥ 0.05 both are below 1e-10 absolute, against
// gradients of order 0.01–1: a relative tolerance of 1e-6 plus 1e-9 absolute.
TEST(BarrierMeasure, GradientMatchesCentralDifferences) {
  std::mt19937_64 rng(11);
  const double step = 1e-6;
  for (const UrModel& model : Models()) {
    Ur10Data data(model), dp(model), dm(model);
    int checked = 0;
    for (int trial = 0; trial < 400 && checked < 100; ++trial) {
      const Vector6d q = RandomQ(&rng);
      ComputeKinematics(model, q, &data);
      if (SigmaMin(data.J_position) < 0.05) continue;
      ++checked;
      Vector6d grad;
      BarrierMeasure(data, &grad);
      for (int i = 0; i < 6; ++i) {
        KinematicsAround(model, q, i, step, &dp, &dm);
        const double fd = (BarrierMeasure(dp) - BarrierMeasure(dm)) / (2.0 * step);
        EXPECT_NEAR(grad[i], fd, 1e-6 * std::abs(fd) + 1e-9) << "trial " << trial << " i " << i;
      }
    }
    EXPECT_EQ(checked, 100);
  }
}

// The anchors of docs/studies/issue-27-barrier (chk.py: UR10 nominal DH, central-difference
// Jacobian): at q_A h = 0.0130619 and ∇h = (0, 0.132254, 0.055112, −0.009128, −0.005877, 0),
// at q_B (the state near an eigenvalue crossing) h/σ_min² = 0.531. h does not depend on
// the base frame (M only rotates) nor on q₁.
TEST(BarrierMeasure, MatchesTheStudysAnchors) {
  const UrModel model = MakeUr10(BaseFrame::kBaseLink);
  Ur10Data data(model);
  Vector6d q_a;
  q_a << 0.3, -1.0, -1.2, 0.6, -0.8, 0.0;
  ComputeKinematics(model, q_a, &data);
  Vector6d grad;
  const double h = BarrierMeasure(data, &grad);
  EXPECT_NEAR(h, 0.0130619, 5e-8);
  Vector6d expected;
  expected << 0.0, 0.132254, 0.055112, -0.009128, -0.005877, 0.0;
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(grad[i], expected[i], 1e-6) << "i " << i;
  EXPECT_LT(std::abs(grad[0]), 1e-14);
  Vector6d q_b;
  q_b << 0.316735, -0.935941, -1.026553, 0.803674, -0.819475, -0.229769;
  ComputeKinematics(model, q_b, &data);
  const double s = SigmaMin(data.J_position);
  EXPECT_NEAR(BarrierMeasure(data) / (s * s), 0.531, 5e-4);
  // Another base frame and another q₁: the same h.
  const UrModel base = MakeUr10(BaseFrame::kBase);
  Ur10Data other(base);
  Vector6d q1 = q_a;
  q1[0] = -2.0;
  ComputeKinematics(base, q1, &other);
  EXPECT_NEAR(BarrierMeasure(other), 0.0130619, 5e-8);
}

TEST(BarrierMeasure, IsZeroWhereTheJacobianLosesRank) {
  const UrModel model = MakeUr10();
  Ur10Data data(model);
  Vector6d q;
  q << 0.3, -1.0, -1.2, 0.6, -0.8, 0.0;
  ComputeKinematics(model, q, &data);
  data.J_position.row(2).setZero();  // rank 2: M's last pivot is exactly 0
  Vector6d grad = Vector6d::Constant(7.0);
  EXPECT_EQ(BarrierMeasure(data, &grad), 0.0);
  EXPECT_EQ(grad, Vector6d::Zero());
}

// Third derivatives against central differences of the analytic Hessian (ur/fk_hessian.h):
// the same error budget as its own test, h = eps^(1/3), tolerance 10 · 1.6 · eps^(2/3) m/rad³.
TEST(BarrierMeasure, PositionThirdDerivativesMatchDifferencesOfTheHessian) {
  const double eps = std::numeric_limits<double>::epsilon();
  const double step = std::cbrt(eps);
  const double tol = 10.0 * 1.6 * std::pow(eps, 2.0 / 3.0);
  std::mt19937_64 rng(13);
  for (const UrModel& model : Models()) {
    Ur10Data data(model), dp(model), dm(model);
    for (int trial = 0; trial < 10; ++trial) {
      const Vector6d q = RandomQ(&rng);
      ComputeKinematics(model, q, &data);
      std::array<std::array<Matrix6d, kNumJoints>, kTaskDim> D3;
      ComputePositionThirdDerivative(data, &D3);
      for (int i = 0; i < 6; ++i) {
        KinematicsAround(model, q, i, step, &dp, &dm);
        std::array<Matrix6d, kTaskDim> Hp, Hm;
        ComputePositionHessian(dp, &Hp);
        ComputePositionHessian(dm, &Hm);
        for (int a = 0; a < kTaskDim; ++a) {
          const Matrix6d fd = (Hp[a] - Hm[a]) / (2.0 * step);
          EXPECT_LT((D3[a][i] - fd).cwiseAbs().maxCoeff(), tol)
              << "trial " << trial << " a " << a << " i " << i;
          // Symmetric in all three indices.
          for (int j = 0; j < 6; ++j) {
            for (int k = 0; k < 6; ++k) {
              ASSERT_EQ(D3[a][i](j, k), D3[a][j](i, k));
              ASSERT_EQ(D3[a][i](j, k), D3[a][i](k, j));
            }
          }
        }
      }
    }
  }
}

}  // namespace
}  // namespace lyapac::ur
