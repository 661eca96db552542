// CVODE check: the zero-order-hold integral of ẋ = J(q)u equals forward kinematics at
// q + T u (so the "true plant" of verify is the continuous-time plant sampled exactly), and the
// Euler output model (eq. 1) has a one-step error of second order in T.
#include "verify/discretization.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "scenarios/scenario.h"
#include "ur/kinematics.h"

namespace lyapac::verify {
namespace {

TEST(Discretization, CvodeMatchesForwardKinematicsAndEulerIsSecondOrder) {
  const auto sc =
      scenarios::LoadScenario(std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml");
  ur::Ur10Data data(sc.model);
  const Vector6d q = (Vector6d() << 0.3, -1.1, 1.4, -0.5, 0.9, 0.2).finished();
  const Vector6d u = (Vector6d() << 0.8, -0.6, 1.2, 0.5, -1.0, 2.0).finished();
  ur::ComputeKinematics(sc.model, q, &data);
  const Vector3d x0 = data.p_BE;
  const Matrix36d J = data.J_position;
  double prev_err = 0.0;
  for (double T : {0.008, 0.004, 0.002, 0.001}) {
    const Vector3d x_cv = IntegrateZeroOrderHold(sc.model, q, x0, u, T, 1e-12, 1e-14);
    ur::ComputeForwardKinematics(sc.model, q + T * u, &data);
    // CVODE's global error at rtol 1e-12 on O(1 m) positions: well below 1e-10 m.
    EXPECT_LT((x_cv - data.p_BE).norm(), 1e-10) << "T = " << T;
    const double err = (x0 + T * J * u - x_cv).norm();
    if (prev_err > 0.0) {
      EXPECT_NEAR(std::log(prev_err / err) / std::log(2.0), 2.0, 0.1);
    }
    prev_err = err;
  }
}

TEST(Discretization, TableHasOneRowPerSampleTime) {
  const auto sc =
      scenarios::LoadScenario(std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml");
  ConstantsOptions co;
  co.jacobian_samples = 200;
  co.critic_bound_method = CriticBoundMethod::kGiven;
  const lyapunov::DesignConstants c = ComputeDesignConstants(sc, co);
  DiscretizationOptions o;
  o.states = 20;
  o.lyapunov.cost_to_go = lyapunov::CostToGo::kBellman;
  const DiscretizationSummary s = RunDiscretizationCheck(sc, c, o);
  ASSERT_EQ(s.rows.size(), 5u);
  for (const auto& r : s.rows) {
    EXPECT_EQ(r.states, 20);
    EXPECT_LT(r.max_fk_vs_cvode_m, 1e-9);
  }
  // Median Euler error grows like T² (orders between consecutive rows near 2).
  EXPECT_TRUE(std::isnan(s.rows[0].order_vs_previous));  // no previous row
  for (size_t i = 1; i < s.rows.size(); ++i) EXPECT_NEAR(s.rows[i].order_vs_previous, 2.0, 0.3);
}

}  // namespace
}  // namespace lyapac::verify
