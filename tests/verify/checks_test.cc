// The registry of verify's stages (verify/checks.h): the stages' flags and config keys, and that
// the verdicts follow the claims registered with their evidence (verify/claims.h).
#include "verify/checks.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "scenarios/scenario.h"
#include "verify/claims.h"

namespace lyapac::verify {
namespace {

TEST(CheckRegistry, EveryEntryIsComplete) {
  std::set<std::string_view> names, flags, keys;
  for (const CheckStage& s : CheckStages()) {
    EXPECT_TRUE(names.insert(s.name).second) << s.name;
    EXPECT_TRUE(flags.insert(s.skip_flag).second) << s.skip_flag;
    EXPECT_TRUE(keys.insert(s.config_key).second) << s.config_key;
    EXPECT_EQ(s.skip_flag.substr(0, 5), "--no-") << s.skip_flag;
    EXPECT_FALSE(s.skip_help.empty()) << s.name;
    EXPECT_NE(s.run, nullptr) << s.name;
    EXPECT_NE(s.json, nullptr) << s.name;
    EXPECT_EQ(FindCheckStage(s.name), &s);
  }
  EXPECT_EQ(FindCheckStage("no such stage"), nullptr);
}

TEST(CheckRegistry, ConfigRecordsEachStageUnderItsKeyAndReadsItBack) {
  VerifyRunConfig cfg;
  cfg.skipped_stages = {"falsification"};
  const nlohmann::json j = cfg.ToJson();
  for (const CheckStage& s : CheckStages()) {
    ASSERT_TRUE(j.contains(std::string(s.config_key))) << s.config_key;
    EXPECT_EQ(j.at(std::string(s.config_key)).get<bool>(), s.name != "falsification");
  }
  const VerifyRunConfig back = VerifyRunConfig::FromJson(j);
  EXPECT_EQ(back.skipped_stages, cfg.skipped_stages);
  EXPECT_FALSE(back.RunsStage("falsification"));
  EXPECT_TRUE(back.RunsStage("trajectory"));
}

TEST(CheckRegistry, ValidateRejectsAnUnknownStage) {
  VerifyRunConfig cfg;
  cfg.skipped_stages = {"trajectroy"};
  EXPECT_THROW(cfg.Validate(), std::invalid_argument);
}

// Without the stages' results, only the claims judged on the sweep and the constants remain,
// in registry order; without summaries, only the constants' claims.
TEST(CheckRegistry, ClaimsWithoutTheirEvidenceHaveNoVerdict) {
  VerifyOutcome o;
  o.constants.lambda_J = 1.0;
  o.constants.gamma_min = 1.0;
  o.constants.gamma = 2.0;
  std::vector<std::string> ids;
  for (const Verdict& v : ComputeVerdicts(o)) ids.push_back(v.id);
  EXPECT_EQ(ids, (std::vector<std::string>{"assumption_1", "gamma_condition"}));
  o.summaries.emplace_back();
  o.summaries.back().sampler = "all";
  ids.clear();
  for (const Verdict& v : ComputeVerdicts(o)) ids.push_back(v.id);
  EXPECT_EQ(ids, (std::vector<std::string>{"assumption_1", "gamma_condition", "critic_law_acts",
                                           "trace_condition_27", "bound_21", "uub_decrease_22"}));
  const std::vector<Verdict> v = ComputeVerdicts(o);
  EXPECT_EQ(v[1].status, VerdictStatus::kHolds);          // Γ = 2 > Γ_min = 1
  EXPECT_EQ(v[3].status, VerdictStatus::kNotApplicable);  // no active sample
  EXPECT_EQ(v[5].status, VerdictStatus::kNotApplicable);  // no sample outside the UUB set
}

}  // namespace
}  // namespace lyapac::verify
