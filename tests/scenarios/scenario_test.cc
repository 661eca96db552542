// Scenario loading, overrides and validation: one test per class of bad input, each asserting
// that the message names the field.
#include "scenarios/scenario.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "controller/actor_critic.h"
#include "controller/network.h"
#include "controller/registry.h"
#include "lyapac_data_dir.h"

namespace lyapac::scenarios {
namespace {

const std::string kSim = std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml";
const std::string kExp = std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-experiment.yaml";

// Expects ParseScenario/LoadScenario to throw std::invalid_argument containing every needle.
template <typename F>
void ExpectError(F&& f, std::initializer_list<std::string> needles) {
  try {
    f();
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    for (const auto& n : needles) {
      EXPECT_NE(std::string(e.what()).find(n), std::string::npos)
          << "message '" << e.what() << "' lacks '" << n << "'";
    }
  }
}

const controller::ActorCriticOptions& AcOf(const Scenario& s) {
  return s.options.Get<controller::ActorCriticOptions>();
}

void ExpectOverrideError(const std::string& ov, std::initializer_list<std::string> needles) {
  ExpectError([&] { LoadScenario(kSim, {ov}); }, needles);
}

TEST(Scenario, PaperFilesCarryThePaperParameters) {
  const Scenario s = LoadScenario(kSim);
  EXPECT_EQ(s.name, "paper-sim");
  EXPECT_DOUBLE_EQ(s.common.sample_time_s, 0.002);
  EXPECT_EQ(AcOf(s).hidden_units, 6);
  EXPECT_DOUBLE_EQ(AcOf(s).actor_learning_rate, 0.01);
  EXPECT_DOUBLE_EQ(AcOf(s).critic.xi, 10.0);
  EXPECT_EQ(s.common.Q, 10.0 * Matrix3d::Identity());
  EXPECT_EQ(s.common.R, 0.1 * Matrix6d::Identity());
  EXPECT_EQ(s.q0, Vector6d::Zero());
  EXPECT_EQ(s.model.frame, ur::BaseFrame::kBaseLink);
  const Scenario e = LoadScenario(kExp);
  EXPECT_EQ(AcOf(e).hidden_units, 15);
  EXPECT_EQ(e.common.Q, 5.0 * Matrix3d::Identity());
  EXPECT_EQ(e.common.R, Matrix6d::Identity());
  EXPECT_NEAR(e.q0[0], 2.0 * M_PI / 3.0, 1e-15);
}

TEST(Scenario, ResolvedYamlRoundTrips) {
  const Scenario s = LoadScenario(kSim, {"actor_critic.hidden_units=9", "cost.R=[1,2,3,4,5,6]"});
  const Scenario r = ParseScenario(ToYaml(s));
  EXPECT_EQ(ToYaml(r), ToYaml(s));
  EXPECT_EQ(AcOf(r).hidden_units, 9);
  EXPECT_DOUBLE_EQ(r.common.R(4, 4), 5.0);
}

TEST(Scenario, OverridesApplyBeforeValidation) {
  const Scenario s = LoadScenario(kSim, {"reference.center_m.2=1.1", "seed=42",
                                         "actor_critic.critic_law=gradient", "controller=dls"});
  EXPECT_DOUBLE_EQ(s.reference.center_m[2], 1.1);
  EXPECT_EQ(s.seed, 42u);
  // The run's seed reaches the networks' initial weights (controller::ControllerContext::seed).
  const auto a = controller::MakeController(s, "ac");
  const auto same = controller::MakeController(s, "ac");
  const auto other = controller::MakeController(LoadScenario(kSim, {"seed=43"}), "ac");
  EXPECT_EQ(a->critic_network()->W_in, same->critic_network()->W_in);
  EXPECT_NE(a->critic_network()->W_in, other->critic_network()->W_in);
  EXPECT_EQ(AcOf(s).critic.law, controller::CriticLaw::kGradient);
  EXPECT_EQ(s.controller, "dls");
  ExpectError([] { ParseOverride("novalue"); }, {"--set", "key.path=value"});
  ExpectOverrideError("reference.center_m.7=1", {"reference.center_m.7", "index"});
}

TEST(ScenarioValidation, WrongVectorLength) {
  ExpectOverrideError("initial_joint_positions_rad=[0,0,0]",
                      {"initial_joint_positions_rad", "expected 6 values", "list of 3"});
  ExpectOverrideError("reference.center_m=[0,0]", {"reference.center_m", "expected 3 values"});
}

// Found by the scenario fuzzer: a map key that is a sequence made yaml-cpp throw BadConversion
// through the loader; it is a named std::invalid_argument now.
TEST(ScenarioValidation, AKeyThatIsNotAStringIsANamedError) {
  try {
    (void)ParseScenario("&a*a []:");
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("scenario: unexpected YAML structure at line 1"),
              std::string::npos)
        << e.what();
  }
}

// Found by the scenario fuzzer: a NUL byte in an unknown key cut what() down to nothing; the
// key is written with \xNN escapes.
TEST(ScenarioValidation, AnErrorNamesAKeyWithControlBytesInFull) {
  try {
    (void)ParseScenario(std::string("name: x\n\"\0abc\": 1\n", 18));
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\\x00abc"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("unknown key"), std::string::npos) << e.what();
  }
}

TEST(ScenarioValidation, NonPositiveSampleTime) {
  ExpectOverrideError("sample_time_s=0", {"sample_time_s", "expected a finite value > 0"});
  ExpectOverrideError("sample_time_s=-0.002", {"sample_time_s"});
}

TEST(ScenarioValidation, NonSymmetricOrIndefiniteWeights) {
  ExpectOverrideError("cost.Q=[[1,2,0],[0,1,0],[0,0,1]]", {"cost.Q", "symmetric"});
  ExpectOverrideError("cost.Q=[[1,0,0],[0,-1,0],[0,0,1]]", {"cost.Q", "positive definite"});
  ExpectOverrideError("cost.R=0", {"cost.R", "positive definite"});
  ExpectOverrideError("cost.R=[[1,2]]", {"cost.R"});
}

TEST(ScenarioValidation, HiddenUnitsBelowOne) {
  ExpectOverrideError("actor_critic.hidden_units=0",
                      {"actor_critic.hidden_units", "expected 1..", "got 0"});
  ExpectOverrideError("actor_critic.hidden_units=2.5", {"actor_critic.hidden_units", "integer"});
}

// Found by the scenario fuzzer: the message printed an out-of-range hidden_units through a
// conversion to long long, which is undefined (UBSan: "1.58889e+125 is outside the range of
// representable values"). The ASan + UBSan leg fails this test on that code.
TEST(ScenarioValidation, HugeIntegerFieldsAreNamedErrorsNotConversions) {
  ExpectOverrideError(
      "actor_critic.hidden_units=1.58888888888888888e125",
      {"actor_critic.hidden_units", "expected 1..128", "got 1.5888888888888889e+125"});
  ExpectOverrideError("actor_critic.hidden_units=-1e300",
                      {"actor_critic.hidden_units", "got -1e+300"});
  // verify_samples is an int: up to INT_MAX loads, one more is refused (it had accepted 1e12).
  EXPECT_EQ(LoadScenario(kSim, {"verify_samples=2147483647"}).verify_samples, 2147483647);
  ExpectOverrideError("verify_samples=2147483648",
                      {"verify_samples", "expected an integer in 1..2147483647", "got 2147483648"});
  ExpectOverrideError("verify_samples=1e12", {"verify_samples", "got 1e+12"});
}

TEST(ScenarioValidation, UnknownNames) {
  ExpectOverrideError("controller=pid", {"controller", "pid", "clik"});
  ExpectOverrideError("reference.type=spiral", {"reference.type", "spiral"});
  ExpectOverrideError("actor_critic.critic_law=dhp", {"actor_critic.critic_law", "dhp"});
  ExpectOverrideError("actor_critic.activation=relu", {"actor_critic.activation", "relu"});
  ExpectOverrideError("feedforward=magic", {"feedforward", "magic"});
  ExpectOverrideError("robot.model=ur7", {"robot.model", "ur7", "ur5e", "ur30"});
  ExpectOverrideError("controllers=[ac,foo]", {"controllers[1]", "foo"});
  ExpectOverrideError("actor_critic.hiden_units=6", {"actor_critic.hiden_units", "unknown key"});
}

TEST(ScenarioValidation, NaNAnywhere) {
  ExpectOverrideError("reference.angular_speed_rad_s=.nan",
                      {"reference.angular_speed_rad_s", "finite"});
  ExpectOverrideError("initial_joint_positions_rad.3=.nan",
                      {"initial_joint_positions_rad[3]", "finite"});
  ExpectOverrideError("cost.Q=[[.nan,0,0],[0,1,0],[0,0,1]]", {"cost.Q[0][0]", "finite"});
  ExpectOverrideError("actor_critic.xi=.inf", {"actor_critic.xi", "finite"});
}

TEST(ScenarioValidation, UnreadableFiles) {
  ExpectError([] { LoadScenario("/nonexistent/lyapac.yaml"); },
              {"cannot read", "/nonexistent/lyapac.yaml"});
  const auto dir = std::filesystem::temp_directory_path() / "lyapac_scenario_test";
  std::filesystem::create_directories(dir);
  const auto bad = dir / "bad.yaml";
  std::ofstream(bad) << "name: [unclosed\n";
  ExpectError([&] { LoadScenario(bad.string()); }, {"malformed YAML"});
  // A CSV reference that does not exist fails when the controller/trajectory is built.
  const Scenario s = LoadScenario(kSim, {"reference.type=csv", "reference.csv_path=missing.csv"});
  ExpectError([&] { controller::MakeTrajectory(s.reference); },
              {"reference.csv_path", "cannot read"});
}

// plant.actuator: a preset by name, written back, refused with the field named.
TEST(Scenario, PlantActuatorIsAPresetReadAndWritten) {
  EXPECT_EQ(LoadScenario(kSim).actuator.name, "exact");
  const Scenario s = LoadScenario(kSim, {"plant.actuator=ur-e-series"});
  EXPECT_EQ(s.actuator.name, "ur-e-series");
  EXPECT_EQ(s.actuator.latency_periods, 1);
  EXPECT_EQ(ParseScenario(ToYaml(s)).actuator.name, "ur-e-series");
  ExpectOverrideError("plant.actuator=ur5", {"plant.actuator", "expected 'exact'", "'ur5'"});
  ExpectOverrideError("plant.latency=2", {"plant.latency", "unknown key"});
}

TEST(ScenarioValidation, InitialStateOutsideJointLimits) {
  ExpectOverrideError("initial_joint_positions_rad.1=7",
                      {"initial_joint_positions_rad[1]", "joint limits"});
}

TEST(Scenario, MakesEveryNamedController) {
  const Scenario s = LoadScenario(kSim, {"duration_s=0.1"});
  for (const auto& name : ControllerNames()) {
    auto c = controller::MakeController(s, name);
    ASSERT_NE(c, nullptr) << name;
  }
  ExpectError([&] { controller::MakeController(s, "nope"); }, {"controller", "nope"});
}

}  // namespace
}  // namespace lyapac::scenarios

namespace lyapac::scenarios {
namespace {

// A relative path that does not exist is looked for under LYAPAC_SCENARIO_DIR and the installed
// scenario directory, as given and by its file name; an absolute one only where it is.
TEST(ScenarioPaths, ARelativePathIsLookedForInTheDataDirectories) {
  ::unsetenv("LYAPAC_SCENARIO_DIR");
  EXPECT_EQ(ScenarioSearchPaths("/abs/x.yaml"), std::vector<std::string>{"/abs/x.yaml"});
  const std::vector<std::string> installed = ScenarioSearchPaths("scenarios/x.yaml");
  ASSERT_EQ(installed.size(), 5u);
  EXPECT_EQ(installed[0], "scenarios/x.yaml");
  EXPECT_EQ(installed[1], std::string(LYAPAC_INSTALL_SCENARIO_DIR) + "/scenarios/x.yaml");
  EXPECT_EQ(installed[2], std::string(LYAPAC_INSTALL_SCENARIO_DIR) + "/x.yaml");
  // Last, the source tree the binary was built from.
  EXPECT_EQ(installed[3], std::string(LYAPAC_SOURCE_DIR) + "/scenarios/scenarios/x.yaml");
  EXPECT_EQ(installed[4], std::string(LYAPAC_SOURCE_DIR) + "/scenarios/x.yaml");
  ::setenv("LYAPAC_SCENARIO_DIR", LYAPAC_SOURCE_DIR "/scenarios", 1);
  const std::string found = ResolveScenarioPath("elsewhere/paper-sim.yaml");
  EXPECT_EQ(found, LYAPAC_SOURCE_DIR "/scenarios/paper-sim.yaml");
  EXPECT_EQ(LoadScenario("elsewhere/paper-sim.yaml").source_path, found);
  try {
    ResolveScenarioPath("elsewhere/no-such.yaml");
    FAIL();
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("cannot read 'elsewhere/no-such.yaml' (looked in: "), std::string::npos) << m;
    EXPECT_NE(m.find(LYAPAC_SOURCE_DIR "/scenarios/no-such.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find(std::string(LYAPAC_INSTALL_SCENARIO_DIR) + "/no-such.yaml"), std::string::npos)
        << m;
  }
  ::unsetenv("LYAPAC_SCENARIO_DIR");
}

}  // namespace
}  // namespace lyapac::scenarios
