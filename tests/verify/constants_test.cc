// Design constants: λ_J is an upper bound over the joint box (checked against fresh draws), the
// norms and the Γ condition follow their definitions, the fit of φ_cM/ε_cM is reported.
#include "verify/constants.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "scenarios/scenario.h"
#include "ur/kinematics.h"

namespace lyapac::verify {
namespace {

TEST(DesignConstants, LambdaJBoundsTheJacobianOverTheJointBox) {
  const auto sc =
      scenarios::LoadScenario(std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml");
  ConstantsOptions o;
  o.jacobian_samples = 3000;
  o.fit_duration_s = 1.0;
  const lyapunov::DesignConstants c = ComputeDesignConstants(sc, o);
  EXPECT_GE(c.lambda_J, c.lambda_J_sampled);
  ur::Ur10Data data(sc.model);
  ur::ComputeKinematics(sc.model, c.lambda_J_argmax, &data);
  EXPECT_DOUBLE_EQ(lyapunov::SpectralNorm36(data.J_position), c.lambda_J);
  // Fresh draws (another seed) never exceed the refined maximum by more than the refinement's
  // tolerance: xtol_rel 1e-10 on q gives a relative change of ‖J‖ far below 1e-6.
  std::mt19937_64 rng(99);
  double worst = 0.0;
  for (int i = 0; i < 20000; ++i) {
    Vector6d q;
    for (int j = 0; j < 6; ++j)
      q[j] =
          std::uniform_real_distribution<double>(sc.model.q_min_rad[j], sc.model.q_max_rad[j])(rng);
    ur::ComputeKinematics(sc.model, q, &data);
    worst = std::max(worst, lyapunov::SpectralNorm36(data.J_position));
  }
  EXPECT_LE(worst, c.lambda_J * (1.0 + 1e-6));
  // The outstretched arm: λ_J close to the reach of the UR10 (≈ 1.3-1.5 m).
  EXPECT_GT(c.lambda_J, 1.2);
  EXPECT_LT(c.lambda_J, 2.0);
  EXPECT_DOUBLE_EQ(c.norm_Q, 10.0);
  EXPECT_DOUBLE_EQ(c.norm_R, 0.1);
  EXPECT_NEAR(c.norm_R_inv, 10.0, 1e-12);
  EXPECT_DOUBLE_EQ(c.K_J, 0.002 * 0.002 * c.lambda_J * c.norm_R_inv);
  EXPECT_DOUBLE_EQ(c.gamma_min,
                   2.0 * (1.0 + 100.0 * c.K_J * c.K_J * c.lambda_J * c.lambda_J) / 10.0);
  EXPECT_DOUBLE_EQ(c.gamma, 2.0 * c.gamma_min);
  EXPECT_DOUBLE_EQ(c.sigma_M, std::sqrt(6.0));
  EXPECT_GT(c.phi_cM, 0.0);
  EXPECT_GT(c.eps_cM, 0.0);
  EXPECT_TRUE(std::isfinite(c.r_e));
  // JSON round trip.
  const lyapunov::DesignConstants back =
      lyapunov::DesignConstantsFromJson(nlohmann::json::parse(ToJson(c).dump()));
  EXPECT_EQ(back.lambda_J, c.lambda_J);
  EXPECT_EQ(back.r_e, c.r_e);
  EXPECT_EQ(back.gamma, c.gamma);
}

TEST(DesignConstants, GivenBoundsAndValidation) {
  const auto sc =
      scenarios::LoadScenario(std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-experiment.yaml");
  ConstantsOptions o;
  o.jacobian_samples = 200;
  o.critic_bound_method = CriticBoundMethod::kGiven;
  o.phi_cM = 1.5;
  o.eps_cM = 0.5;
  o.gamma = 7.0;
  const lyapunov::DesignConstants c = ComputeDesignConstants(sc, o);
  EXPECT_EQ(c.phi_cM, 1.5);
  EXPECT_EQ(c.gamma, 7.0);
  EXPECT_DOUBLE_EQ(c.sigma_M, std::sqrt(15.0));
  o.gamma_factor = 0.5;
  o.gamma = 0.0;
  EXPECT_THROW(ComputeDesignConstants(sc, o), std::invalid_argument);
  EXPECT_THROW(CriticBoundMethodFromString("bogus"), std::invalid_argument);
}

}  // namespace
}  // namespace lyapac::verify
