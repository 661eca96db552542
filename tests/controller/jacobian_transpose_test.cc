// The Jacobian-transpose controller "jt" (controller/jacobian_transpose.h), the controller added
// as its own two files and one registry row: its command, its scenario section (read, named
// errors, written back) and the commands that take any registered controller (simulate's
// closed loop, the optimality gap).
#include "controller/jacobian_transpose.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <stdexcept>
#include <string>

#include "controller/registry.h"
#include "controller/simulation.h"
#include "controller/trajectory.h"
#include "scenarios/scenario.h"
#include "ur/kinematics.h"
#include "verify/optimality_gap.h"

namespace lyapac::controller {
namespace {

const std::string kSim = std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml";

TEST(JacobianTranspose, IsRegisteredWithItsSection) {
  const ControllerEntry* e = FindController("jt");
  ASSERT_NE(e, nullptr);
  EXPECT_FALSE(e->learns);
  EXPECT_FALSE(e->filtered);
  ASSERT_EQ(e->sections.size(), 1u);
  EXPECT_EQ(e->sections[0].name, "jt");
}

// u = u_d + K Jᵀ e, with J the position Jacobian at q (from the kinematics, not the controller)
// and u_d the feed-forward of the zero rule: u = K Jᵀ e exactly.
TEST(JacobianTranspose, CommandsTheTransposeOfTheErrorMappedByJ) {
  scenarios::Scenario s = scenarios::LoadScenario(kSim, {"jt.gain=2.5", "feedforward=zero"});
  s.duration_s = 0.01;
  const auto ctl = MakeController(s, "jt");
  const Vector6d q = (Vector6d() << 0.3, -1.0, -1.2, 0.6, -0.8, 0.1).finished();
  ur::Ur10Data data(s.model);
  ur::ComputeKinematics(s.model, q, &data);
  const Vector3d x_d = data.p_BE + Vector3d(0.01, -0.02, 0.005);
  StepOutput out;
  ASSERT_EQ(ctl->Step(0, q, x_d, x_d, &out), StepStatus::kOk);
  const Vector6d expected = 2.5 * data.J_position.transpose() * (x_d - data.p_BE);
  EXPECT_LT((out.u_raw - expected).norm(), 1e-14 * expected.norm()) << out.u_raw.transpose();
  EXPECT_EQ(ctl->name(), "jt");
}

// Where T J u_d = G, the predicted error is (I − T K J Jᵀ) e (eq. 3).
TEST(JacobianTranspose, PredictedErrorContractsByTheTransposeStep) {
  scenarios::Scenario s = scenarios::LoadScenario(kSim, {"jt.gain=3"});
  s.duration_s = 0.01;
  const auto ctl = MakeController(s, "jt");
  const Vector6d q = (Vector6d() << 0.3, -1.0, -1.2, 0.6, -0.8, 0.1).finished();
  ur::Ur10Data data(s.model);
  ur::ComputeKinematics(s.model, q, &data);
  const Vector3d e(0.02, 0.01, -0.015), G(1e-4, -2e-4, 5e-5);
  const Vector3d x_d = data.p_BE + e;
  StepOutput out;
  ASSERT_EQ(ctl->Step(0, q, x_d, x_d + G, &out), StepStatus::kOk);
  ASSERT_FALSE(out.clamped);
  const double T = s.common.sample_time_s;
  const Matrix3d JJt = data.J_position * data.J_position.transpose();
  const Vector3d expected = (Matrix3d::Identity() - T * 3.0 * JJt) * e;
  EXPECT_LT((out.e_next - expected).norm(), 1e-12) << out.e_next.transpose();
  EXPECT_LT(out.e_next.norm(), e.norm());
}

TEST(JacobianTranspose, ScenarioSectionIsReadCheckedAndWritten) {
  const scenarios::Scenario s = scenarios::LoadScenario(kSim, {"jt.gain=7.25"});
  EXPECT_EQ(s.options.Get<JacobianTransposeOptions>().gain, 7.25);
  const std::string yaml = scenarios::ToYaml(s);
  EXPECT_NE(yaml.find("jt:\n  gain: 7.25"), std::string::npos) << yaml;
  EXPECT_EQ(scenarios::ParseScenario(yaml).options.Get<JacobianTransposeOptions>().gain, 7.25);
  for (const auto& [set, needle] :
       {std::pair<std::string, std::string>{"jt.gain=-1", "jt.gain: expected a finite value >= 0"},
        {"jt.gian=1", "jt.gian: unknown key (expected one of: gain)"},
        {"jt.gain=fast", "jt.gain: expected a number, got 'fast'"}}) {
    try {
      scenarios::LoadScenario(kSim, {set});
      ADD_FAILURE() << set << ": expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
}

// The closed loop of the paper's simulation converges (the gain is within T K λ_max(J Jᵀ) < 2
// along the run), and the optimality gap scores it like any registered controller.
TEST(JacobianTranspose, TracksThePaperReferenceAndHasAnOptimalityGap) {
  scenarios::Scenario s = scenarios::LoadScenario(kSim, {"duration_s=5"});
  const auto ctl = MakeController(s, "jt");
  const auto ref = MakeTrajectory(s.reference);
  SimulationOptions o;
  o.duration_s = s.duration_s;
  o.q0 = s.q0;
  const SimulationResult r = Simulate(*ref, ctl.get(), o);
  EXPECT_LT(r.summary.final_error_m, 0.01) << r.summary.final_error_m;
  verify::GapOptions g;
  g.horizon_s = 0.2;
  g.controllers = {"jt", "clik"};
  const verify::GapResult gap = verify::ComputeOptimalityGap(s, g);
  ASSERT_TRUE(gap.optimum_converged());
  ASSERT_EQ(gap.controllers.size(), 2u);
  EXPECT_EQ(gap.controllers[0].name, "jt");
  EXPECT_GE(gap.controllers[0].relative_gap, 0.0);
}

}  // namespace
}  // namespace lyapac::controller
