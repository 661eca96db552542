// weights.json of `lyapac train` (scenarios/weights_file.h): round trip, malformed files, and the
// scenario key ac_certified.weights.
#include "scenarios/weights_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "controller/certified.h"
#include "scenarios/scenario.h"

namespace lyapac::scenarios {
namespace {

controller::TrainedCorrection Sample() {
  controller::TrainedCorrection c;
  c.gate_low_m = 0.002;
  c.gate_high_m = 0.01;
  c.phase_rate_rad_s = 0.2;
  c.phase_offset_rad = 0.0;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int i = 0; i < c.A.size(); ++i) c.A.data()[i] = N(rng) * std::pow(10.0, (i % 9) - 4);
  c.provenance.model = "ur10";
  c.provenance.sample_time_s = 0.002;
  c.provenance.scenario_name = "paper-sim";
  c.provenance.scenario_hash = Fnv1a64Hex("x");
  c.provenance.seed = 7;
  c.provenance.git_revision = "abc";
  c.provenance.optimum_cost = 1417.726876;
  c.provenance.optimum_horizon_s = 20.0;
  c.provenance.settings = R"({"ridge":1e-08})";
  c.provenance.prior_feedback_gain_1_s = 3.0;  // paper-sim's ac_certified section
  c.provenance.prior_nullspace_sigma_gain = 0.0;
  c.provenance.prior_speed_fraction = 0.95;
  // paper-sim's problem, read from the file itself.
  const Scenario s = LoadScenario(std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml");
  c.provenance.Q = s.common.Q;
  c.provenance.R = s.common.R;
  c.provenance.feedforward = "jacobian_pinv";
  c.provenance.reference = controller::TrainingReference(s.reference);
  return c;
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseWeightsJson(text, "w.json");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(WeightsFile, RoundTripGivesTheSameDoubles) {
  const controller::TrainedCorrection c = Sample();
  const controller::TrainedCorrection r =
      ParseWeightsJson(WeightsToJson(c, R"({"solves":3})"), "m");
  EXPECT_EQ(r.A, c.A);  // bit for bit
  EXPECT_EQ(r.gate_low_m, c.gate_low_m);
  EXPECT_EQ(r.gate_high_m, c.gate_high_m);
  EXPECT_EQ(r.phase_rate_rad_s, c.phase_rate_rad_s);
  EXPECT_EQ(r.provenance.seed, 7u);
  EXPECT_EQ(r.provenance.optimum_cost, c.provenance.optimum_cost);
  EXPECT_EQ(r.provenance.scenario_hash, c.provenance.scenario_hash);
  EXPECT_EQ(nlohmann::json::parse(r.provenance.settings)["ridge"].get<double>(), 1e-8);
  EXPECT_EQ(r.source, "m");
  // FNV-1a 64 of "a" (the algorithm's published test vector).
  EXPECT_EQ(Fnv1a64Hex("a"), "af63dc4c8601ec8c");
}

TEST(WeightsFile, MalformedFilesNameTheField) {
  const nlohmann::json good = nlohmann::json::parse(WeightsToJson(Sample(), ""));
  auto with = [&](auto edit) {
    nlohmann::json j = good;
    edit(j);
    return ErrorOf(j.dump());
  };
  EXPECT_NE(ErrorOf("{not json").find("expected JSON"), std::string::npos);
  EXPECT_NE(with([](auto& j) { j["format"] = "other"; }).find("format"), std::string::npos);
  EXPECT_NE(with([](auto& j) { j["version"] = 2; }).find("version: expected 1"), std::string::npos);
  EXPECT_NE(with([](auto& j) { j["A"].erase(0); }).find("A: expected 6 rows, got 5"),
            std::string::npos);
  EXPECT_NE(with([](auto& j) { j["A"][2].erase(0); }).find("A[2]: expected 55 numbers, got 54"),
            std::string::npos);
  EXPECT_NE(with([](auto& j) { j["A"][0][3] = "x"; }).find("A[0][3]: expected a finite number"),
            std::string::npos);
  EXPECT_NE(with([](auto& j) { j["gate_m"] = {0.01, 0.002}; }).find("gate_m"), std::string::npos);
  EXPECT_NE(with([](auto& j) { j["provenance"].erase("model"); }).find("provenance.model"),
            std::string::npos);
  EXPECT_NE(with([](auto& j) { j["phase"]["rate_rad_s"] = "fast"; }).find("phase.rate_rad_s"),
            std::string::npos);
  EXPECT_NE(with([](auto& j) {
              j["provenance"]["prior"].erase("feedback_gain_1_s");
            }).find("provenance.prior.feedback_gain_1_s"),
            std::string::npos);
}

TEST(WeightsFile, TheScenarioKeyLoadsTheWeightsAndRefusesAnotherPlant) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("lyapac_weights_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "w.json").string();
  std::ofstream(path) << WeightsToJson(Sample(), "");
  const std::string scenario = std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml";
  const Scenario s = LoadScenario(scenario, {"ac_certified.weights=" + path});
  const auto& o = s.options.Get<controller::CertifiedOptions>();
  ASSERT_NE(o.correction, nullptr);
  EXPECT_EQ(o.correction->A, Sample().A);
  EXPECT_EQ(o.weights, path);
  // The resolved YAML keeps the path and reads back to the same weights.
  const Scenario again = ParseScenario(ToYaml(s));
  EXPECT_EQ(again.options.Get<controller::CertifiedOptions>().correction->A, Sample().A);
  try {
    LoadScenario(scenario, {"ac_certified.weights=" + path, "sample_time_s=0.008"});
    ADD_FAILURE() << "weights trained at T = 2 ms loaded at 8 ms";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("trained for model ur10, T = 0.002"), std::string::npos)
        << e.what();
  }
  try {
    LoadScenario(scenario, {"ac_certified.weights=" + path, "ac_certified.feedback_gain_1_s=5"});
    ADD_FAILURE() << "weights fitted on the prior with K = 3 loaded with K = 5";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fitted on top of the prior with feedback_gain_1_s = 3"),
              std::string::npos)
        << e.what();
  }
  try {
    LoadScenario(scenario, {"ac_certified.weights=" + path, "cost.R=0.2", "feedforward=zero",
                            "reference.center_m=[0,0,1.1]"});
    ADD_FAILURE() << "weights trained on another cost, feed-forward and reference loaded";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("trained on another problem, it differs in cost.R, feedforward "
                     "('jacobian_pinv' vs 'zero'), reference"),
              std::string::npos)
        << m;
  }
  // Another start is fine: the features see q.
  EXPECT_NO_THROW(LoadScenario(
      scenario, {"ac_certified.weights=" + path, "initial_joint_positions_rad=[0.1,0,0,0,0,0]"}));
  try {
    LoadScenario(scenario, {"ac_certified.weights=" + (dir / "missing.json").string()});
    ADD_FAILURE() << "a missing file loaded";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ac_certified.weights: cannot read"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace lyapac::scenarios
