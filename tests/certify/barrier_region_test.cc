// (P1) with the filter's singularity barrier (issue 27, item 3; docs/studies/issue-27-barrier
// §3 and step S4): the whole box resolved into proved leaves (σ_min ≥ s) and leaves below the
// barrier (h < h_min), so that every q of the box with h(q) ≥ h_min lies in the region; the
// re-check confirms the leaves below the barrier with its own bound.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>

#include "certify/certify.h"
#include "certify/certify_check.h"
#include "certify_test_util.h"
#include "lyapunov/certificate.h"
#include "ur/barrier_measure.h"
#include "ur/kinematics.h"

namespace lyapac {
namespace {

// q_A of the study (§1): σ_min = 0.126, h = 0.0130619 (UR10, no tool).
const Vector6d kQa = (Vector6d() << 0.3, -1.0, -1.2, 0.6, -0.8, 0.0).finished();
constexpr double kHmin = 0.012;  // > s² = 0.01; q_A's h is above it, parts of the box are not

// SmallProblem's filter and limits (paper-sim's T, Q, reference) over ±0.05 rad around q_A on
// joints 2-5, with the barrier h ≥ kHmin.
certify::CertifyProblem BarrierProblem(double h_min = kHmin, double half_width = 0.05) {
  certify::CertifyProblem p = certify::testing::SmallProblem();
  for (int j = 1; j <= 4; ++j) {
    p.q_min_rad[j] = kQa[j] - half_width;
    p.q_max_rad[j] = kQa[j] + half_width;
  }
  p.filter.barrier = true;
  p.filter.barrier_h_min = h_min;
  p.filter.barrier_gamma = 0.2;
  p.filter.barrier_hessian_bound = 20.0;
  p.filter.barrier_margin_abs = 1e-13;
  p.filter.barrier_margin_rel = 1e-9;
  return p;
}

double FloatH(const ur::UrModel& m, const Vector6d& q) {
  ur::Ur10Data d(m);
  ur::ComputeKinematics(m, q, &d);
  return ur::BarrierMeasure(d, nullptr);
}

Vector6d UniformIn(const certify::CertifyProblem& p, std::mt19937_64* rng) {
  Vector6d q;
  for (int j = 0; j < 6; ++j) {
    q[j] = std::uniform_real_distribution<double>(p.q_min_rad[j], p.q_max_rad[j])(*rng);
  }
  return q;
}

struct SampleCounts {
  long long high_outside = 0;   // h ≥ h_min (1 + 1e-9) but not in a proved leaf
  long long high_in_below = 0;  // h ≥ h_min in a leaf below the barrier
  long long in_proved = 0, in_below = 0;
};

// 10⁵ uniform q of the box against the region of c (its leaves, looked up as run-ur does).
SampleCounts Sample(const certify::CertifyProblem& p, const lyapunov::Certificate& c, int n) {
  const lyapunov::CertifiedRegion region(c);
  std::mt19937_64 rng(27);
  SampleCounts k;
  for (int i = 0; i < n; ++i) {
    const Vector6d q = UniformIn(p, &rng);
    const double h = FloatH(p.model, q);
    const lyapunov::RegionStatus st = region.CheckJoints(q);
    k.in_proved += st == lyapunov::RegionStatus::kInside;
    k.in_below += st == lyapunov::RegionStatus::kBelowBarrier;
    if (h >= kHmin * (1.0 + 1e-9) && st != lyapunov::RegionStatus::kInside) ++k.high_outside;
    if (h >= kHmin && st == lyapunov::RegionStatus::kBelowBarrier) ++k.high_in_below;
  }
  return k;
}

certify::CertifyOptions Options() {
  certify::CertifyOptions o = certify::testing::SmallOptions();
  o.joints.max_depth = 40;
  o.volume_samples = 0;
  return o;
}

TEST(BarrierRegion, TheWholeBoxIsProvedOrBelowTheBarrier) {
  const certify::CertifyProblem p = BarrierProblem();
  const lyapunov::Certificate c = certify::Certify(p, Options());
  ASSERT_TRUE(c.holds) << c.statement << " " << c.first_failure.numbers.dump();
  EXPECT_TRUE(c.barrier_region_complete);
  EXPECT_GT(c.joint_counts.proved, 0);
  EXPECT_GT(c.joint_counts.below_barrier, 0);
  EXPECT_EQ(c.joint_counts.excluded + c.joint_counts.undecided + c.joint_counts.failed, 0);
  EXPECT_EQ(c.joint_leaves.status.find_first_not_of("pb"), std::string::npos);
  EXPECT_EQ(c.base_depth, -1);  // the whole box, not a tube around a run
  EXPECT_NE(c.statement.find("h(q) ≥ h_min lies in the region"), std::string::npos);
  EXPECT_EQ(c.constant("barrier_h_min"), kHmin);
  // q_A itself: h = 0.01306 ≥ h_min, so in the region.
  EXPECT_GT(FloatH(p.model, kQa), kHmin);
  EXPECT_TRUE(lyapunov::InCertifiedRegion(c, kQa));
  const SampleCounts k = Sample(p, c, 100000);
  EXPECT_EQ(k.high_outside, 0);
  EXPECT_EQ(k.high_in_below, 0);
  EXPECT_GT(k.in_proved, 10000);
  EXPECT_GT(k.in_below, 10000);
  // Every proved leaf's σ bound reaches s; the assumptions say what the barrier does not prove.
  for (std::size_t i = 0; i < c.joint_leaves.path.size(); ++i) {
    if (c.joint_leaves.status[i] == 'p') EXPECT_GE(c.joint_leaves.sigma_lower_m[i], 0.1);
  }
  bool stated = false;
  for (const std::string& s : c.assumptions.not_proved)
    stated = stated || s.find("keeps h ≥ h_min from step to step") != std::string::npos;
  EXPECT_TRUE(stated);
}

// A prover that calls a box below the barrier when h at its midpoint is (in floating point):
// the sampling above finds q with h ≥ h_min in such leaves, and the re-check refuses them.
TEST(BarrierRegion, AMidpointProverIsCaughtBySamplingAndByTheRecheck) {
  const certify::CertifyProblem p = BarrierProblem();
  lyapunov::Certificate c = certify::Certify(p, Options());
  ASSERT_TRUE(c.holds);
  std::vector<int> branched, fixed;
  certify::JointSplitPlan(p.model, &branched, &fixed);
  const certify::Box root = certify::JointRootBox(p.q_min_rad, p.q_max_rad, fixed);
  certify::BranchAndBoundOptions bo;
  bo.max_depth = 40;
  bo.split_depth = 3;
  const auto planted = certify::BranchAndBound(
      root, branched,
      [&p](const certify::Box& b) {
        certify::BoxResult r;
        r.data.fill(0.0);
        r.data[0] = certify::SigmaMinLowerBound(p.model, b);
        if (r.data[0] >= p.sigma_min_m) {
          r.decision = certify::BoxDecision::kProved;
          return r;
        }
        Vector6d m;
        for (int i = 0; i < 6; ++i) m[i] = b[i].mid();
        r.decision = FloatH(p.model, m) < kHmin ? certify::BoxDecision::kBelowBarrier
                                                : certify::BoxDecision::kSplit;
        return r;
      },
      bo);
  lyapunov::Certificate bad = c;
  bad.joint_leaves = {};
  for (const auto& l : planted.leaves) {
    bad.joint_leaves.path.push_back(l.path);
    bad.joint_leaves.status.push_back(lyapunov::ToChar(l.status));
    bad.joint_leaves.sigma_lower_m.push_back(l.data[0]);
  }
  lyapunov::BuildRegionIndex(&bad);
  const SampleCounts k = Sample(p, bad, 100000);
  EXPECT_GT(k.high_in_below, 0);
  const certify::CheckSummary s = certify::CheckCertificate(bad);
  EXPECT_FALSE(s.passed);
  ASSERT_FALSE(s.failures.empty());
  // Every failure is a leaf the planted prover called below the barrier.
  for (const certify::CheckFailure& f : s.failures) {
    EXPECT_EQ(f.obligation, "P1") << f.message;
    const auto at = std::find(bad.joint_leaves.path.begin(), bad.joint_leaves.path.end(), f.path);
    ASSERT_NE(at, bad.joint_leaves.path.end()) << f.path;
    EXPECT_EQ(bad.joint_leaves.status[at - bad.joint_leaves.path.begin()], 'b') << f.path;
  }
}

TEST(BarrierRegion, TheRecheckPassesAndRefusesAProvedLeafCalledBelow) {
  // Half the box (each re-check takes a few seconds on the whole one).
  const certify::CertifyProblem p = BarrierProblem(kHmin, 0.025);
  lyapunov::Certificate c = certify::Certify(p, Options());
  ASSERT_TRUE(c.holds);
  const certify::CheckSummary ok = certify::CheckCertificate(c);
  EXPECT_TRUE(ok.passed) << ok.FullReport();
  long long below = 0;
  for (char st : c.joint_leaves.status) below += st == 'b';
  EXPECT_EQ(ok.joint_leaves_checked, static_cast<long long>(c.joint_leaves.status.size()));
  EXPECT_GT(below, 0);
  // The first proved leaf whose midpoint has h ≥ h_min, called below the barrier.
  std::vector<int> branched, fixed;
  certify::JointSplitPlan(p.model, &branched, &fixed);
  const certify::Box root = certify::JointRootBox(p.q_min_rad, p.q_max_rad, fixed);
  std::size_t i = 0;
  for (; i < c.joint_leaves.path.size(); ++i) {
    if (c.joint_leaves.status[i] != 'p') continue;
    const certify::Box b = certify::BoxOfPath(root, branched, c.joint_leaves.path[i]);
    Vector6d m;
    for (int j = 0; j < 6; ++j) m[j] = b[j].mid();
    if (FloatH(p.model, m) >= kHmin) break;
  }
  ASSERT_LT(i, c.joint_leaves.path.size());
  c.joint_leaves.status[i] = 'b';
  const certify::CheckSummary bad = certify::CheckCertificate(c);
  EXPECT_FALSE(bad.passed);
  ASSERT_EQ(bad.failures_total, 1) << bad.FullReport();
  EXPECT_EQ(bad.failures[0].path, c.joint_leaves.path[i]);
  // An undecided leaf voids the claim that {h ≥ h_min} lies in the region.
  c.joint_leaves.status[i] = 'u';
  const certify::CheckSummary undecided = certify::CheckCertificate(c);
  EXPECT_FALSE(undecided.passed);
  ASSERT_FALSE(undecided.failures.empty());
  EXPECT_NE(undecided.failures[0].message.find("every leaf p or b"), std::string::npos);
}

TEST(BarrierRegion, AThresholdNotAboveSSquaredOrABudgetThatRunsOutFails) {
  const lyapunov::Certificate low = certify::Certify(BarrierProblem(0.01), Options());
  EXPECT_FALSE(low.holds);
  EXPECT_EQ(low.first_failure.obligation, "P0");
  EXPECT_NE(low.first_failure.message.find("not above s²"), std::string::npos);
  certify::CertifyOptions o = Options();
  o.joints.max_boxes = 64;  // one box per subtree of split depth 3 … not enough
  const lyapunov::Certificate poor = certify::Certify(BarrierProblem(), o);
  EXPECT_FALSE(poor.holds);
  EXPECT_FALSE(poor.barrier_region_complete);
  EXPECT_EQ(poor.first_failure.obligation, "P1");
  EXPECT_NE(poor.first_failure.message.find("--max-boxes"), std::string::npos);
  EXPECT_EQ(poor.first_failure.box_lo.size(), 6u);
}

TEST(BarrierRegion, TheCertificateRoundTripsAndSpeaksOnlyForTheSameBarrier) {
  const certify::CertifyProblem p = BarrierProblem();
  const lyapunov::Certificate c = certify::Certify(p, Options());
  ASSERT_TRUE(c.holds);
  const lyapunov::Certificate back = lyapunov::CertificateFromJson(lyapunov::ToJson(c));
  EXPECT_EQ(lyapunov::ToJson(back), lyapunov::ToJson(c));
  EXPECT_TRUE(back.filter.barrier);
  EXPECT_EQ(back.filter.barrier_h_min, kHmin);
  EXPECT_TRUE(back.barrier_region_complete);
  EXPECT_EQ(back.joint_counts.below_barrier, c.joint_counts.below_barrier);
  // A q in a leaf below the barrier is named as such.
  const lyapunov::CertifiedRegion region(c);
  std::mt19937_64 rng(3);
  bool found = false;
  for (int i = 0; i < 1000 && !found; ++i) {
    const Vector6d q = UniformIn(p, &rng);
    if (region.CheckJoints(q) != lyapunov::RegionStatus::kBelowBarrier) continue;
    found = true;
    EXPECT_LT(FloatH(p.model, q), kHmin);
    EXPECT_EQ(lyapunov::ToString(region.Check(q, 0.01, 0.0)), "below_barrier");
  }
  EXPECT_TRUE(found);
  // A filter without the barrier, or with another h_min, is not the one certified.
  controller::LyapunovFilterConstants other = p.filter;
  other.barrier = false;
  const auto refuse = [&](const controller::LyapunovFilterConstants& f, const char* field) {
    try {
      lyapunov::CheckCompatible(c, p.model, f.sample_time_s, f.Q, p.model.qd_max_rad_s, f);
      ADD_FAILURE() << "accepted " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  refuse(other, "filter.barrier");
  other = p.filter;
  other.barrier_h_min = 0.013;
  refuse(other, "filter.barrier.h_min");
  EXPECT_NO_THROW(lyapunov::CheckCompatible(c, p.model, p.filter.sample_time_s, p.filter.Q,
                                            p.model.qd_max_rad_s, p.filter));
}

}  // namespace
}  // namespace lyapac
