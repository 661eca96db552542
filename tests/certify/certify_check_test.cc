// certify/certify_check.h: the MPFI re-check passes a certificate Certify made (after a JSON round
// trip) and fails a tampered one, naming the leaf or constant.
#include "certify/certify_check.h"

#include <gtest/gtest.h>

#include "certify/certify.h"
#include "tests/certify/certify_test_util.h"

namespace {

using namespace lyapac;

const lyapunov::Certificate& Small() {
  static const lyapunov::Certificate c = lyapunov::CertificateFromJson(
      nlohmann::json::parse(lyapunov::ToJson(certify::Certify(certify::testing::SmallProblem(),
                                                              certify::testing::SmallOptions()))
                                .dump()));
  return c;
}

bool HasCheckFailure(const certify::CheckSummary& s, const std::string& obligation) {
  for (const auto& f : s.failures) {
    if (f.obligation == obligation) return true;
  }
  return false;
}

TEST(CertifyCheck, PassesTheCertificateCertifyMade) {
  ASSERT_TRUE(Small().holds);
  const certify::CheckSummary s = certify::CheckCertificate(Small());
  EXPECT_TRUE(s.passed) << s.FullReport();
  EXPECT_EQ(s.joint_leaves_checked, static_cast<long long>(Small().joint_leaves.path.size()));
  EXPECT_EQ(s.error_leaves_checked, static_cast<long long>(Small().error_leaves.path.size()));
}

TEST(CertifyCheck, ExcludedAndUndecidedLeavesNeedNoRecheck) {
  auto p = certify::testing::SmallProblem();
  p.q_min_rad[2] = -0.1;  // through the elbow singularity
  auto o = certify::testing::SmallOptions();
  o.joints.max_depth = 12;
  o.joints.base_depth = 8;
  const lyapunov::Certificate c = certify::Certify(p, o);
  ASSERT_TRUE(c.holds);
  ASSERT_GT(c.joint_counts.excluded + c.joint_counts.undecided, 0);
  const certify::CheckSummary s = certify::CheckCertificate(c);
  EXPECT_TRUE(s.passed) << s.FullReport();
  EXPECT_EQ(s.joint_leaves_checked, c.joint_counts.proved);
  lyapunov::Certificate bad = c;  // a leaf marked proved that is excluded fails the re-check
  const std::size_t i = bad.joint_leaves.status.find('x');
  ASSERT_NE(i, std::string::npos);
  bad.joint_leaves.status[i] = 'p';
  EXPECT_TRUE(HasCheckFailure(certify::CheckCertificate(bad), "P1"));
}

TEST(CertifyCheck, RaisedSigmaFailsP1Leaves) {
  lyapunov::Certificate c = Small();
  c.region.sigma_min_m = 0.5;  // above σ_min anywhere in the box
  const certify::CheckSummary s = certify::CheckCertificate(c);
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "P1")) << s.FullReport();
  // Every joint leaf fails (σ_min ≤ 0.27 in this box), and the (P2) leaves, which use s, too.
  EXPECT_GE(s.failures_total, static_cast<long long>(c.joint_leaves.path.size()));
}

TEST(CertifyCheck, RemovedLeafFailsCoverage) {
  lyapunov::Certificate c = Small();
  c.joint_leaves.path.pop_back();
  c.joint_leaves.status.pop_back();
  c.joint_leaves.sigma_lower_m.pop_back();
  const certify::CheckSummary s = certify::CheckCertificate(c);
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "coverage")) << s.FullReport();
}

TEST(CertifyCheck, TamperedKappaAndConstantsFail) {
  lyapunov::Certificate c = Small();
  c.error_leaves.kappa.back() = 1e-12;  // too small to give any decrease at large y
  certify::CheckSummary s = certify::CheckCertificate(c);
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "P2")) << s.FullReport();
  c = Small();
  for (auto& k : c.constants) {
    if (k.name == "H_rig_m") k.value *= 0.5;
  }
  s = certify::CheckCertificate(c);
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "P0")) << s.FullReport();
}

TEST(CertifyCheck, ACertificateThatDoesNotHoldFails) {
  const lyapunov::Certificate c = certify::Certify(certify::testing::SmallProblem(1e-4, false),
                                                   certify::testing::SmallOptions());
  const certify::CheckSummary s = certify::CheckCertificate(c);
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "claim"));
}

}  // namespace
