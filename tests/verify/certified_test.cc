// The verified controller end to end on the paper's scenarios (issue: done-when), its sampled
// true-plant check (verify/certified_decrease.h) passing and failing, and the region check.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "certify/region_check.h"
#include "controller/registry.h"
#include "controller/simulation.h"
#include "controller/trajectory.h"
#include "scenarios/scenario.h"
#include "verify/certified_decrease.h"

namespace lyapac::verify {
namespace {

std::string ScenarioPath(const std::string& name) {
  return std::string(LYAPAC_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
}

controller::SimulationResult RunClosedLoop(const scenarios::Scenario& s,
                                           const std::string& controller) {
  auto ctl = controller::MakeController(s, controller);
  const auto ref = controller::MakeTrajectory(s.reference);
  controller::SimulationOptions o;
  o.duration_s = s.duration_s;
  o.q0 = s.q0;
  return controller::Simulate(*ref, ctl.get(), o);
}

const controller::LyapunovFilterOptions& Filter(const scenarios::Scenario& s) {
  return s.options.Get<controller::CertifiedOptions>().filter;
}

// The check of the scenario's controller over its certificate region.
CertifiedDecreaseOptions OptionsFor(const scenarios::Scenario& s) {
  CertifiedDecreaseOptions o;
  o.controller = s.controller;
  o.region = s.certificate;
  return o;
}

class PaperScenario : public ::testing::TestWithParam<const char*> {};

TEST_P(PaperScenario, AcCertifiedConvergesWithinTheLimitsAndStaysInItsRegion) {
  const auto s = scenarios::LoadScenario(ScenarioPath(GetParam()));
  const auto r = RunClosedLoop(s, "ac-certified");
  ASSERT_TRUE(r.summary.time_to_1cm_s.has_value());
  EXPECT_LT(*r.summary.time_to_1cm_s, 5.0);
  EXPECT_EQ(r.summary.raw_limit_exceedances, 0);  // its own output, before any clamping
  EXPECT_EQ(r.summary.clamped_steps, 0);
  EXPECT_EQ(r.summary.filter_infeasible_steps, 0);
  const certify::RegionCheck c =
      certify::CheckRegion(s.certificate, s.model, r.steps, Filter(s).ball_radius_m);
  ASSERT_TRUE(c.covered_from_step.has_value());
  EXPECT_EQ(*c.covered_from_step, 0);
  EXPECT_GE(c.min_sigma_after_entry, s.certificate.sigma_min_m);
}

TEST_P(PaperScenario, SampledTruePlantDecreaseHoldsOutsideTheBall) {
  auto s = scenarios::LoadScenario(ScenarioPath(GetParam()), {"controller=ac-certified"});
  CertifiedDecreaseOptions o = OptionsFor(s);
  o.samples = 4000;
  o.seed = 3;
  o.falsify_starts = 2;
  o.falsify_evals = 100;
  const auto sum = RunCertifiedDecrease(s, o);
  EXPECT_GT(sum.evaluated, 2000);
  EXPECT_EQ(sum.violations, 0);
  EXPECT_EQ(sum.factor_violations, 0);
  EXPECT_LE(sum.max_ratio, -Filter(s).alpha * (1.0 - 1e-6));
  EXPECT_LT(sum.falsify_best_ratio, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Both, PaperScenario, ::testing::Values("paper-sim", "paper-experiment"));

TEST(CertifiedDecrease, DoesNotDependOnTheThreadCount) {
  auto s = scenarios::LoadScenario(ScenarioPath("paper-sim"), {"controller=ac-certified"});
  CertifiedDecreaseOptions o = OptionsFor(s);
  o.samples = 600;
  o.falsify_starts = 2;
  o.falsify_evals = 50;
  o.threads = 1;
  const auto a = ToJson(RunCertifiedDecrease(s, o));
  o.threads = 3;
  const auto b = ToJson(RunCertifiedDecrease(s, o));
  EXPECT_EQ(a, b);
}

TEST(CertifiedDecrease, WithoutTheRemainderBoundTheTruePlantIncreases) {
  // The broken filter trusts the linear model: near the ball, fast commands make the FK
  // remainder exceed what the constraint left, and the sampled check must see it.
  auto s = scenarios::LoadScenario(
      ScenarioPath("paper-sim"),
      {"controller=ac-certified-filter", "ac_certified.include_remainder=false"});
  CertifiedDecreaseOptions o = OptionsFor(s);
  o.samples = 4000;
  o.falsify_starts = 0;
  const auto sum = RunCertifiedDecrease(s, o);
  EXPECT_GT(sum.violations + sum.factor_violations, 0);
  EXPECT_GT(sum.max_ratio, -Filter(s).alpha);
}

TEST(CertifiedDecrease, RefusesAControllerWithoutTheFilter) {
  const auto s = scenarios::LoadScenario(ScenarioPath("paper-sim"));
  try {
    RunCertifiedDecrease(s, OptionsFor(s));
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("controller"), std::string::npos) << e.what();
  }
}

TEST(RegionCheck, ARunOutsideTheBoxIsNotCovered) {
  auto s = scenarios::LoadScenario(ScenarioPath("paper-sim"),
                                   {"certificate.joint_box_rad.2=[-0.5, 0.2]"});
  const auto r = RunClosedLoop(s, "ac-certified");
  const certify::RegionCheck c =
      certify::CheckRegion(s.certificate, s.model, r.steps, Filter(s).ball_radius_m);
  // q3 leaves [-0.5, 0.2] early and the error only shrinks below r much later: covered from
  // a later step, never from 0.
  ASSERT_TRUE(c.covered_from_step.has_value());
  EXPECT_GT(*c.covered_from_step, 0);
}

}  // namespace
}  // namespace lyapac::verify
