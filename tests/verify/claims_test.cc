// The one claim registry (verify/claims.h): ids users depend on, in order, every entry complete,
// the certificate's and the gap's verdicts, the nearest id, and README's table as rendered.
#include "verify/claims.h"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace lyapac::verify {
namespace {

TEST(Claims, IdsAreTheStableOnesInOrder) {
  EXPECT_EQ(ClaimIds(ClaimSource::kVerify),
            (std::vector<std::string>{
                "assumption_1", "gamma_condition", "critic_law_acts", "trace_condition_27",
                "bound_21", "uub_decrease_22", "trajectory_dL_negative", "trajectory_uub",
                "tracking_converges", "fine_discretization", "certified_decrease"}));
  EXPECT_EQ(ClaimIds(ClaimSource::kCertify),
            (std::vector<std::string>{"certificate", "invariant_ball", "runs_covered"}));
  EXPECT_EQ(ClaimIds(ClaimSource::kGap), (std::vector<std::string>{"gap_below:<controller>"}));
  EXPECT_EQ(ClaimIds(ClaimSource::kTesting),
            (std::vector<std::string>{"lyapunov_decrease", "uub_ball", "kkt", "optimality_gap"}));
}

TEST(Claims, EveryEntryIsCompleteAndJudgedWhereItsSourceSays) {
  std::set<std::string_view> ids;
  for (const ClaimEntry& c : Claims()) {
    EXPECT_TRUE(ids.insert(c.id).second) << c.id;
    EXPECT_FALSE(c.claim.empty()) << c.id;
    EXPECT_FALSE(c.equation.empty()) << c.id;
    EXPECT_FALSE(c.holds.empty()) << c.id;
    EXPECT_FALSE(c.estimator.empty()) << c.id;
    EXPECT_EQ(c.judge_verify != nullptr, c.source == ClaimSource::kVerify) << c.id;
    EXPECT_EQ(c.judge_certificate != nullptr, c.source == ClaimSource::kCertify) << c.id;
    EXPECT_EQ(FindClaim(c.id), &c) << c.id;
  }
  EXPECT_EQ(FindClaim("gap_below:clik")->source, ClaimSource::kGap);
  EXPECT_EQ(FindClaim("gap_below:"), nullptr);
  EXPECT_EQ(FindClaim("bound21"), nullptr);
}

TEST(Claims, NearestIdIsSuggestedWithinAThirdOfItsLength) {
  EXPECT_EQ(NearestClaimId("bound21", ClaimSource::kVerify), "bound_21");
  EXPECT_EQ(NearestClaimId("trajectory_uubb", ClaimSource::kVerify), "trajectory_uub");
  EXPECT_EQ(NearestClaimId("certificat", ClaimSource::kCertify), "certificate");
  EXPECT_EQ(NearestClaimId("zzzzzzzz", ClaimSource::kVerify), "");
  EXPECT_EQ(NearestClaimId("bound_21", ClaimSource::kCertify), "");
  // Case-insensitive: the case of a letter is no edit.
  EXPECT_EQ(NearestClaimId("BOUND21", ClaimSource::kVerify), "bound_21");
  EXPECT_EQ(NearestClaimId("Runs_Covered", ClaimSource::kCertify), "runs_covered");
  EXPECT_EQ(NearestClaimId("CERTIFICAT", ClaimSource::kCertify), "certificate");
}

TEST(Claims, CertifyVerdictsFollowTheCertificate) {
  lyapunov::Certificate c;
  c.holds = false;
  c.first_failure.present = true;
  c.first_failure.obligation = "P3";
  c.first_failure.message = "D(y) is not below y";
  std::vector<Verdict> v = CertificateVerdicts(c);
  ASSERT_EQ(v.size(), ClaimIds(ClaimSource::kCertify).size());
  EXPECT_EQ(v[0].id, "certificate");
  EXPECT_EQ(v[0].status, VerdictStatus::kFails);
  EXPECT_NE(v[0].evidence.find("first failure: P3"), std::string::npos) << v[0].evidence;
  EXPECT_EQ(v[1].id, "invariant_ball");
  EXPECT_EQ(v[1].status, VerdictStatus::kFails);
  EXPECT_EQ(v[2].id, "runs_covered");
  EXPECT_EQ(v[2].status, VerdictStatus::kNotApplicable);  // no run recorded
  c.holds = c.invariant_ball_proved = c.filter_covers_remainder = true;
  c.first_failure = {};
  c.runs.resize(1);
  c.runs[0].controller = "ac-certified";
  c.runs[0].covered = true;
  c.runs_covered = true;
  v = CertificateVerdicts(c);
  for (const Verdict& x : v) EXPECT_EQ(x.status, VerdictStatus::kHolds) << x.id;
}

TEST(Claims, GapVerdictsFollowTheThresholdAndTheGroundTruth) {
  GapResult r;
  r.horizon_s = 0.1;
  r.optimum.status = solvers::SolverStatus::kOptimal;
  r.optimum.cost = 100.0;
  r.controllers.resize(2);
  r.controllers[0].name = "clik";
  r.controllers[0].relative_gap = 0.2;
  r.controllers[1].name = "dls";
  r.controllers[1].relative_gap = 0.3;
  std::vector<Verdict> v = GapVerdicts(r, 0.25);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].id, "gap_below:clik");
  EXPECT_EQ(v[0].status, VerdictStatus::kHolds);
  EXPECT_EQ(v[1].status, VerdictStatus::kFails);
  r.optimum.status = solvers::SolverStatus::kMaxIterations;  // gaps meaningless
  EXPECT_EQ(GapVerdicts(r, 10.0)[0].status, VerdictStatus::kFails);
}

// README's claim table is the registry's, row for row (`lyapac claims` prints it).
TEST(Claims, ReadmeTableIsTheRegistrys) {
  std::ifstream in(std::string(LYAPAC_SOURCE_DIR) + "/README.md");
  ASSERT_TRUE(in);
  const std::string table = ClaimTableMarkdown();
  const std::string header = table.substr(0, table.find('\n'));
  std::string line, found;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line == header) inside = true;
    if (inside && line.empty()) break;
    if (inside) found += line + "\n";
  }
  EXPECT_EQ(found, table) << "README.md's claim table differs from `lyapac claims`";
}

}  // namespace
}  // namespace lyapac::verify
