#include "solvers/tracking_problem.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "tests/solvers/test_problems.h"
#include "tests/util/eigen_compare.h"

namespace lyapac::solvers {
namespace {

using lyapac::testing::MatricesNear;
using testing::MakeUr10Map;
using testing::MakeUr10Spec;

constexpr double kEps = std::numeric_limits<double>::epsilon();

// Expects construction to throw std::invalid_argument whose message contains `field`.
void ExpectRejected(const TrackingProblemSpec& spec, const std::string& field) {
  try {
    TrackingProblem p(MakeUr10Map(), spec);
    ADD_FAILURE() << "expected std::invalid_argument naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("expected"), std::string::npos) << e.what();
  }
}

TEST(TrackingProblem, RejectsBadInputBeforeAnySolve) {
  auto map = MakeUr10Map();
  const TrackingProblemSpec good = MakeUr10Spec(*map, 10);
  EXPECT_NO_THROW(TrackingProblem(map, good));

  TrackingProblemSpec s = good;
  s.u_d.clear();
  s.x_d.resize(1);
  ExpectRejected(s, "horizon");  // N = 0

  s = good;
  s.x_d.pop_back();
  ExpectRejected(s, "x_d");

  s = good;
  s.x_d[3][1] = std::numeric_limits<double>::quiet_NaN();
  ExpectRejected(s, "x_d[3]");

  s = good;
  s.u_d[4][0] = std::numeric_limits<double>::infinity();
  ExpectRejected(s, "u_d[4]");

  s = good;
  s.enforce_position_limits = true;
  s.q_min_rad = s.q0 - Vector6d::Constant(1.0);
  s.q_max_rad = s.q0 + Vector6d::Constant(1.0);
  s.q0[2] += 1.5;  // outside its limits: infeasible
  ExpectRejected(s, "q0[2]");

  s = good;
  s.enforce_position_limits = true;
  s.q_min_rad[1] = s.q_max_rad[1] = 0.0;
  ExpectRejected(s, "q_min_rad/q_max_rad[1]");

  s = good;
  s.enforce_speed_limits = true;
  s.qd_max_rad_s[5] = 0.0;
  ExpectRejected(s, "qd_max_rad_s[5]");

  s = good;
  s.sample_time_s = 0.0;
  ExpectRejected(s, "sample_time_s");

  s = good;
  s.Q(2, 2) = -1.0;
  ExpectRejected(s, "Q");

  s = good;
  s.R(0, 1) = 0.5;  // asymmetric
  ExpectRejected(s, "R");

  s = good;
  s.Q_terminal(0, 0) = -1.0;
  ExpectRejected(s, "Q_terminal");

  EXPECT_THROW(TrackingProblem(nullptr, good), std::invalid_argument);
}

TEST(TrackingProblem, CostIsSumOfStageCostsAndMatchesPerStepTerms) {
  auto map = MakeUr10Map();
  const TrackingProblem p(map, MakeUr10Spec(*map, 20));
  std::vector<Vector6d> u(20);
  for (int k = 0; k < 20; ++k) u[k] = Vector6d::Constant(0.01 * k - 0.1);
  const Trajectory t = p.Rollout(u);
  ASSERT_EQ(t.q.size(), 21u);
  EXPECT_LE(p.DynamicsResidual(t), 4.0 * kEps * 2.0);
  // q(k+1) − q(k) − T u(k) re-evaluated in floating point: a few ulps of |q| ≤ 2.
  double sum = p.InitialStateCost();
  for (int k = 0; k < 20; ++k) sum += p.ControlCost(k, u[k], nullptr);
  for (int k = 1; k <= 20; ++k) sum += p.StateCost(k, t.q[k], nullptr, nullptr);
  const double cost = p.Cost(t);
  // 41 terms summed in two orders: round-off ≲ 41 · eps · cost.
  EXPECT_NEAR(cost, sum, 41 * kEps * cost);
  EXPECT_NEAR(p.ReducedCostAndGradient(u, nullptr, nullptr), cost, 41 * kEps * cost);
  const std::vector<double> stages = p.StageCosts(t);
  ASSERT_EQ(stages.size(), 21u);
  EXPECT_NEAR(stages[0], p.InitialStateCost() + p.ControlCost(0, u[0], nullptr), 1e-15 * cost);
}

// Central differences of the reduced cost: truncation h²/6·|V'''| and round-off
// ≈ n_terms · eps · |V| / h (V sums 2N + 1 terms). With h = eps^(1/3) the round-off term
// dominates; the tolerance is that bound (with a factor 2) plus eps^(2/3) for truncation.
TEST(TrackingProblem, AdjointGradientMatchesFiniteDifferences) {
  auto map = MakeUr10Map();
  const int N = 30;
  const TrackingProblem p(map, MakeUr10Spec(*map, N));
  std::vector<Vector6d> u(N);
  for (int k = 0; k < N; ++k) u[k] << 0.1, -0.2, 0.05 * k, 0.3, -0.1, 0.2;
  std::vector<Vector6d> grad, costate;
  const double V = p.ReducedCostAndGradient(u, &grad, &costate);
  const double h = std::cbrt(kEps);
  const double tol = 2.0 * (2 * N + 1) * kEps * std::max(1.0, V) / h + std::pow(kEps, 2.0 / 3.0);
  for (int k = 0; k < N; ++k) {
    for (int i = 0; i < 6; ++i) {
      std::vector<Vector6d> up = u, um = u;
      up[k][i] += h;
      um[k][i] -= h;
      const double fd = (p.ReducedCostAndGradient(up, nullptr, nullptr) -
                         p.ReducedCostAndGradient(um, nullptr, nullptr)) /
                        (2.0 * h);
      ASSERT_NEAR(grad[k][i], fd, tol) << "k=" << k << " i=" << i;
    }
  }
  // Stationarity reading of (eq. 8): ∂V/∂u(k) = −R u_e(k) + T λ(k+1).
  const Vector6d ue = p.spec().u_d[3] - u[3];
  EXPECT_TRUE(MatricesNear(grad[3], -p.spec().R * ue + p.sample_time_s() * costate[3], 1e-14));
}

// The exact state Hessian JᵀWJ − Σ (We)_a ∂²f_a against central differences of the analytic
// gradient −JᵀWe: round-off ≈ eps·|g|/h, truncation h²·|g'''|; both ≲ ‖W‖(L² + L‖e‖)·eps^(2/3),
// L ≤ 1.3 m (reach); a factor 10 covers the constants.
TEST(TrackingProblem, StateHessianMatchesFiniteDifferencesOfGradient) {
  auto map = MakeUr10Map();
  const TrackingProblem p(map, MakeUr10Spec(*map, 10));
  const double h = std::cbrt(kEps);
  const double L = 1.3, W = 10.0;
  for (int k : {1, 5, 10}) {  // k = 10 = N uses Q_terminal
    Vector6d q = p.spec().q0 + Vector6d::Constant(0.05 * k);
    const double tol = 10.0 * W * (L * L + L * p.Error(k, q).norm()) * std::pow(kEps, 2.0 / 3.0);
    Vector6d g;
    Matrix6d H;
    p.StateCost(k, q, &g, &H);
    Matrix6d H_fd;
    for (int j = 0; j < 6; ++j) {
      Vector6d qp = q, qm = q, gp, gm;
      qp[j] += h;
      qm[j] -= h;
      p.StateCost(k, qp, &gp, nullptr);
      p.StateCost(k, qm, &gm, nullptr);
      H_fd.col(j) = (gp - gm) / (2.0 * h);
    }
    EXPECT_TRUE(MatricesNear(H, H_fd, tol)) << "k=" << k;
  }
}

TEST(TrackingProblem, BoundViolationAndProjectedGradient) {
  auto map = MakeUr10Map();
  TrackingProblemSpec s = MakeUr10Spec(*map, 5);
  s.enforce_speed_limits = true;
  s.qd_max_rad_s = Vector6d::Constant(1.0);
  const TrackingProblem p(map, s);
  std::vector<Vector6d> u(5, Vector6d::Zero());
  u[2][3] = 1.25;
  EXPECT_DOUBLE_EQ(p.BoundViolation(p.Rollout(u)), 0.25);
  EXPECT_TRUE(std::isfinite(p.ProjectedReducedGradient(u)));
  s.enforce_position_limits = true;
  s.q_min_rad = s.q0 - Vector6d::Constant(1.0);
  s.q_max_rad = s.q0 + Vector6d::Constant(1.0);
  const TrackingProblem p2(map, s);
  EXPECT_TRUE(std::isnan(p2.ProjectedReducedGradient(u)));
}

}  // namespace
}  // namespace lyapac::solvers
