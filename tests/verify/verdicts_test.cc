// The paper-scenario verdicts for fixed seeds, recorded as expectations. A change in a verdict
// fails this suite and must be explained in the commit that changes it. The configuration is a
// small version of the CLI default (fewer samples and search evaluations) so the suite stays fast;
// the full sweeps are CLI runs (`lyapac verify ... --samples 1000000`).
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "scenarios/scenario.h"
#include "verify/run.h"

namespace lyapac::verify {
namespace {

std::map<std::string, std::string> RunVerdicts(const std::string& name, std::uint64_t seed,
                                               bool ground_truth = false,
                                               std::vector<std::string> overrides = {}) {
  VerifyRunConfig cfg;
  cfg.scenario_path = std::string(LYAPAC_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
  cfg.overrides = overrides;
  cfg.seed = seed;
  cfg.samples = 400;
  cfg.constants.seed = seed;
  cfg.constants.jacobian_samples = 4000;
  cfg.falsify.starts = 2;
  cfg.falsify.local_max_evaluations = 100;
  cfg.falsify.global_max_evaluations = 300;
  cfg.discretization_states = 30;
  if (ground_truth) {
    // Two Ipopt solves per evaluation: a smaller run of the same checks.
    cfg.lyapunov.cost_to_go = lyapunov::CostToGo::kGroundTruth;
    cfg.lyapunov.horizon_steps = 25;
    cfg.samples = 40;
    cfg.trajectory_ground_truth_stride = 500;
    cfg.falsify.starts = 1;
    cfg.falsify.local_max_evaluations = 20;
    cfg.falsify.global_max_evaluations = 20;
    cfg.discretization_states = 10;
  }
  cfg.Validate();
  const scenarios::Scenario sc = scenarios::LoadScenario(cfg.scenario_path, cfg.overrides);
  cfg.scenario_controller = sc.controller;  // as reports::SetScenarioSubject does
  cfg.certificate_region = sc.certificate;
  VerifyOutcome o;
  o.constants = ComputeDesignConstants(sc, cfg.constants);
  o.records = RunSweep(sc, o.constants, cfg.MakeSweepOptions(2, 0, 1));
  o.complete = true;
  Postprocess(sc, cfg, &o);
  std::map<std::string, std::string> out;
  for (const auto& v : o.verdicts) out[v.id] = std::string(ToString(v.status));
  return out;
}

const std::map<std::string, std::string> kExpected = {
    {"assumption_1", "holds"},
    {"gamma_condition", "holds"},
    {"critic_law_acts", "fails"},              // feed-forward jacobian_pinv: G − G_d = 0
    {"trace_condition_27", "not applicable"},  // … so the law never acts
    {"bound_21", "fails"},
    {"uub_decrease_22", "fails"},
    {"trajectory_dL_negative", "fails"},
    {"trajectory_uub", "fails"},
    {"tracking_converges", "fails"},  // RMS error ≈ 1.2 m (docs/design.md, "Caveat")
    {"fine_discretization", "holds"},
};

TEST(PaperVerdicts, PaperSimSeed1) { EXPECT_EQ(RunVerdicts("paper-sim", 1), kExpected); }
TEST(PaperVerdicts, PaperExperimentSeed1) {
  EXPECT_EQ(RunVerdicts("paper-experiment", 1), kExpected);
}
// J(k) from the Ipopt ground truth instead of the rollout: the same verdicts.
TEST(PaperVerdicts, PaperSimSeed1GroundTruthCostToGo) {
  EXPECT_EQ(RunVerdicts("paper-sim", 1, true), kExpected);
}
// With the verified controller as the scenario's controller, its own claim is judged too (the
// paper's claims stay about the paper's actor-critic, for comparison).
TEST(PaperVerdicts, PaperSimSeed1WithAcCertified) {
  auto expected = kExpected;
  expected["certified_decrease"] = "holds";
  EXPECT_EQ(RunVerdicts("paper-sim", 1, false, {"controller=ac-certified"}), expected);
}
TEST(PaperVerdicts, PaperSimWithTheBrokenFilterFailsItsClaim) {
  const auto v =
      RunVerdicts("paper-sim", 1, false,
                  {"controller=ac-certified-filter", "ac_certified.include_remainder=false"});
  EXPECT_EQ(v.at("certified_decrease"), "fails");
}
TEST(PaperVerdicts, PaperExperimentSeed1GroundTruthCostToGo) {
  EXPECT_EQ(RunVerdicts("paper-experiment", 1, true), kExpected);
}

}  // namespace
}  // namespace lyapac::verify
