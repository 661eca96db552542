// lyapunov/certificate.h: the JSON round trip and CheckCompatible's refusals, each naming the
// first field that differs.
#include "lyapunov/certificate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "certify/branch_and_bound.h"
#include "certify/certify.h"
#include "tests/certify/certify_test_util.h"
#include "ur/calibration.h"

namespace {

using namespace lyapac;

lyapunov::Certificate Small() {
  return certify::Certify(certify::testing::SmallProblem(), certify::testing::SmallOptions());
}

TEST(Certificate, JsonRoundTripIsExact) {
  const lyapunov::Certificate c = Small();
  ASSERT_TRUE(c.holds);
  const nlohmann::json j = lyapunov::ToJson(c);
  const lyapunov::Certificate back = lyapunov::CertificateFromJson(nlohmann::json::parse(j.dump()));
  EXPECT_EQ(lyapunov::ToJson(back), j);
  EXPECT_EQ(back.constant("c_rig"), c.constant("c_rig"));
  EXPECT_EQ(back.joint_leaves.path, c.joint_leaves.path);
  EXPECT_EQ(back.filter.L, c.filter.L);
  EXPECT_TRUE(j["any_actor_output"].get<bool>());
  for (const char* k : {"holds", "radius_m", "alpha", "region", "constants", "filter", "model",
                        "search", "first_failure", "wall_time_s", "git_revision"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
}

// CertifiedSteps against the worst case it bounds, iterated: y(0) = √λ_max e0, y(k+1) =
// √(1 − α) y(k) in long double, until y ≤ √λ_min · target. N is that count plus the one step of
// rounding allowance (or one more, where the iteration lands within an ulp of the level).
// The filter constants of a rate case, and the worst case the rate bounds: y(0) = √λ_max e0,
// y(k+1) = max(√(1 − α) y(k), y(k) − δ) (the second term when δ > 0) in long double, steps until
// y ≤ √λ_min · target.
controller::LyapunovFilterConstants RateConstants(double lmin, double lmax, double alpha,
                                                  double delta) {
  controller::LyapunovFilterConstants k;
  k.lambda_min_Q = lmin;
  k.lambda_max_Q = lmax;
  k.alpha = alpha;
  k.decrease_step = delta;
  k.ball_radius_m = 1e-4;
  return k;
}

long long WorstCaseSteps(const controller::LyapunovFilterConstants& k, double e0, double target) {
  long double y = std::sqrt(static_cast<long double>(k.lambda_max_Q)) * e0;
  const long double level = std::sqrt(static_cast<long double>(k.lambda_min_Q)) * target;
  const long double f = std::sqrt(1.0L - k.alpha);
  long long n = 0;
  while (y > level) {
    y = k.decrease_step > 0.0 ? std::max(f * y, y - static_cast<long double>(k.decrease_step))
                              : f * y;
    ++n;
  }
  return n;
}

TEST(CertifiedRate, StepsAreTheWorstCaseIterationPlusOne) {
  struct Case {
    double lmin, lmax, alpha, e0, target;
  };
  for (const Case& t : {Case{10.0, 10.0, 1e-4, 1.5, 0.01}, Case{1.0, 4.0, 1e-3, 0.7, 0.01},
                        Case{2.0, 3.0, 0.05, 0.3, 0.02}}) {
    const controller::LyapunovFilterConstants k = RateConstants(t.lmin, t.lmax, t.alpha, 0.0);
    const long long n = WorstCaseSteps(k, t.e0, t.target);
    const long long N = lyapunov::CertifiedSteps(k, t.e0, t.target);
    EXPECT_GE(N, n + 1) << t.alpha;
    EXPECT_LE(N, n + 2) << t.alpha;
  }
  controller::LyapunovFilterConstants k;
  k.lambda_min_Q = k.lambda_max_Q = 1.0;
  k.alpha = 1e-4;
  k.ball_radius_m = 1e-4;
  EXPECT_EQ(lyapunov::CertifiedSteps(k, 0.005, 0.01), 0);  // already below the target
  EXPECT_THROW(lyapunov::CertifiedSteps(k, 1.0, 1e-5), std::invalid_argument);  // inside the ball
}

// With the decrease cap δ the worst case is y(k+1) = max(√(1 − α) y(k), y(k) − δ) (the filter's
// b above the ball), iterated in long double until y ≤ √λ_min · target: CertifiedSteps covers it
// with at most the rounding allowance to spare (Ŷ and r′ = 1 − δ/Ŷ cost a step or two). At the
// same α the cap only relaxes the factor: N is at least the factor's count (to the allowance),
// and equal to it when δ is too large to bind (the last case).
TEST(CertifiedRate, WithADecreaseCapStepsCoverTheWorstCaseIteration) {
  struct Case {
    double lmin, lmax, alpha, delta, e0, target;
  };
  for (const Case& t :
       {Case{5.0, 5.0, 0.02, 3.2e-4, 1.25, 0.01}, Case{1.0, 4.0, 0.01, 1e-3, 0.7, 0.01},
        Case{2.0, 3.0, 0.05, 1e-2, 0.3, 0.02}, Case{5.0, 5.0, 0.02, 1.0, 1.25, 0.01}}) {
    const controller::LyapunovFilterConstants k = RateConstants(t.lmin, t.lmax, t.alpha, t.delta);
    const long long n = WorstCaseSteps(k, t.e0, t.target);
    const long long N = lyapunov::CertifiedSteps(k, t.e0, t.target);
    EXPECT_GE(N, n + 1) << t.delta;
    EXPECT_LE(N, n + 3) << t.delta;
    controller::LyapunovFilterConstants factor_only = k;
    factor_only.decrease_step = 0.0;
    const long long N_factor = lyapunov::CertifiedSteps(factor_only, t.e0, t.target);
    EXPECT_GE(N + 2, N_factor) << t.delta;
    if (t.delta == 1.0) EXPECT_LE(std::abs(N - N_factor), 2) << t.delta;
  }
}

// A hand-made certificate: joints 2-5 branched; the first cut is joint 3 (the widest, 2 rad).
lyapunov::Certificate TwoLevel() {
  lyapunov::Certificate c;
  c.region.q_min_rad << -1, -0.5, -1, -0.5, -0.5, -1;
  c.region.q_max_rad << 1, 0.5, 1, 0.5, 0.5, 1;
  c.branched_joints = {1, 2, 3, 4};
  c.fixed_joints = {0, 5};
  c.joint_leaves.path = {"0", "10", "11"};  // "1…": the upper half of joint 3, then joint 2
  c.joint_leaves.status = "pxu";
  c.joint_leaves.sigma_lower_m = {0.2, 0.01, 0.05};
  lyapunov::BuildRegionIndex(&c);
  return c;
}

TEST(Certificate, InCertifiedRegionDescendsTheBisection) {
  lyapunov::Certificate c = TwoLevel();
  ASSERT_EQ(c.region_index.child.size(), 5u);
  Vector6d q = Vector6d::Zero();
  q[2] = -0.5;  // lower half of joint 3: the proved leaf
  EXPECT_TRUE(lyapunov::InCertifiedRegion(c, q));
  q[2] = 0.5;  // upper half: excluded ("10": q2 < 0) or undecided ("11")
  q[1] = -0.2;
  EXPECT_FALSE(lyapunov::InCertifiedRegion(c, q));
  q[1] = 0.2;
  EXPECT_FALSE(lyapunov::InCertifiedRegion(c, q));
  q[2] = -0.5;
  q[0] = 1.5;  // joint 1 outside the box
  EXPECT_FALSE(lyapunov::InCertifiedRegion(c, q));
  q[0] = 0.0;
  q[5] = -1.0;  // joint 6 on the box's edge
  EXPECT_TRUE(lyapunov::InCertifiedRegion(c, q));
  // The same answers without the index (a leaf scan).
  c.region_index = {};
  EXPECT_TRUE(lyapunov::InCertifiedRegion(c, q));
  q[2] = 0.5;
  EXPECT_FALSE(lyapunov::InCertifiedRegion(c, q));
  // The index of a set of paths that is not prefix-free is left empty.
  c.joint_leaves.path = {"0", "01"};
  c.joint_leaves.status = "pp";
  lyapunov::BuildRegionIndex(&c);
  EXPECT_TRUE(c.region_index.child.empty());
}

// The monitor's region (CertifiedRegion, run-ur) sends a state on a cut to the same leaf as
// certify's seeds and the run coverage (InCertifiedRegion): the upper half. Before, the monitor
// sent it to the lower one, and ur-sim's start of ur5e-500hz (q on a cut of the default box) was
// "in an unproved leaf" at step 0 of a run that certify reported covered.
TEST(Certificate, TheMonitorsRegionSendsAStateOnACutWhereCertifyDoes) {
  const lyapunov::Certificate c = TwoLevel();
  const lyapunov::CertifiedRegion region(c);
  int on_cut = 0;
  for (double q2 : {-0.5, 0.0, 0.5}) {
    for (double q1 : {-0.2, 0.0, 0.2}) {
      Vector6d q = Vector6d::Zero();
      q[1] = q1;
      q[2] = q2;
      const bool inside = region.Check(q, 0.0, 0.0) == lyapunov::RegionStatus::kInside;
      EXPECT_EQ(inside, lyapunov::InCertifiedRegion(c, q)) << q.transpose();
      on_cut += q2 == 0.0;
    }
  }
  // On the first cut (q3 = 0) both say: the upper half, not the proved lower leaf.
  Vector6d q = Vector6d::Zero();
  EXPECT_EQ(region.Check(q, 0.0, 0.0), lyapunov::RegionStatus::kUnprovedLeaf);
  EXPECT_EQ(on_cut, 3);
}

TEST(Certificate, RunCoverageSummary) {
  lyapunov::RunCoverage r;
  r.t0_s = 0.0;
  r.sample_time_s = 0.5;
  r.step_status = "--rrbb";
  lyapunov::SummarizeRunCoverage(&r);
  EXPECT_TRUE(r.covered);
  EXPECT_EQ(r.entry_step, 2);
  EXPECT_EQ(r.entry_s, 1.0);
  EXPECT_EQ(r.covered_from_step, 2);
  r.step_status = "-r-rb";
  lyapunov::SummarizeRunCoverage(&r);
  EXPECT_FALSE(r.covered);
  EXPECT_EQ(r.entry_step, 1);
  EXPECT_EQ(r.uncovered_steps_after, 1);
  EXPECT_EQ(r.covered_from_step, 3);
}

TEST(Certificate, MissingFieldIsNamed) {
  nlohmann::json j = lyapunov::ToJson(Small());
  j["region"].erase("sigma_min_m");
  try {
    lyapunov::CertificateFromJson(j);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("region.sigma_min_m"), std::string::npos) << e.what();
  }
}

struct RobotSetUp {
  ur::UrModel model;
  double T;
  Matrix3d Q;
  Vector6d qd;
  controller::LyapunovFilterConstants k;
};

RobotSetUp SetupOf(const lyapunov::Certificate& c) {
  return {c.model, c.filter.sample_time_s, c.filter.Q, c.filter.qd_max_rad_s, c.filter};
}

std::string Refusal(const lyapunov::Certificate& c, const RobotSetUp& s) {
  try {
    lyapunov::CheckCompatible(c, s.model, s.T, s.Q, s.qd, s.k);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Certificate, CheckCompatibleAcceptsTheSameSetUpAndNamesTheFirstDifference) {
  const lyapunov::Certificate c = Small();
  EXPECT_EQ(Refusal(c, SetupOf(c)), "");
  RobotSetUp s = SetupOf(c);
  s.T = 0.008;
  EXPECT_NE(Refusal(c, s).find("filter.sample_time_s"), std::string::npos);
  s = SetupOf(c);
  s.Q(1, 1) = 5.0;
  EXPECT_NE(Refusal(c, s).find("filter.Q.1.1"), std::string::npos);
  s = SetupOf(c);
  s.model = ur::MakeUr10e(ur::BaseFrame::kBaseLink);
  EXPECT_NE(Refusal(c, s).find("model.name"), std::string::npos);
  s = SetupOf(c);
  s.model.frame = ur::BaseFrame::kBase;
  EXPECT_NE(Refusal(c, s).find("model.frame"), std::string::npos);
  s = SetupOf(c);
  s.qd[2] = 1.0;
  EXPECT_NE(Refusal(c, s).find("filter.qd_max_rad_s.2"), std::string::npos);
  s = SetupOf(c);
  s.k.c *= 2;
  EXPECT_NE(Refusal(c, s).find("filter.c"), std::string::npos);
  s = SetupOf(c);
  s.k.alpha = 0.01;
  EXPECT_NE(Refusal(c, s).find("filter.alpha"), std::string::npos);
  // Another actuator than the certificate's: the controller refuses it.
  s = SetupOf(c);
  s.k.actuator = "ur-cb3";
  EXPECT_NE(Refusal(c, s).find("filter.actuator"), std::string::npos);
  s = SetupOf(c);
  s.k.residual_bound_rad = 1e-6;
  EXPECT_NE(Refusal(c, s).find("filter.residual_bound_rad"), std::string::npos);
  lyapunov::Certificate bad = c;
  bad.holds = false;
  EXPECT_NE(Refusal(bad, SetupOf(c)).find("holds"), std::string::npos);
  // A calibrated arm (even one whose calibration is its own nominal table) is another chain
  // than the one the certificate encloses.
  s = SetupOf(c);
  s.model = ur::ApplyCalibration(c.model, ur::CalibrationFromDh(c.model));
  EXPECT_NE(Refusal(c, s).find("robot.calibration"), std::string::npos);
}

namespace region_test {

using lyapunov::CertifiedRegion;
using lyapunov::RegionStatus;

// The midpoint of a leaf's box, recomputed by certify::BoxOfPath (the branch and bound's own
// bisection: an independent path from CertifiedRegion's descent).
Vector6d LeafMidpoint(const lyapunov::Certificate& c, const std::string& path) {
  const certify::Box root =
      certify::JointRootBox(c.region.q_min_rad, c.region.q_max_rad, c.fixed_joints);
  const certify::Box b = certify::BoxOfPath(root, c.branched_joints, path);
  Vector6d q;
  for (int i = 0; i < kNumJoints; ++i) q[i] = b[i].mid();
  return q;
}

TEST(CertifiedRegion, EveryLeafMidpointFindsItsLeaf) {
  lyapunov::Certificate c = Small();
  ASSERT_GT(c.joint_leaves.path.size(), 4u);
  // Mark every third leaf failed and every fifth undecided: membership must follow the leaves.
  for (std::size_t i = 0; i < c.joint_leaves.status.size(); ++i) {
    if (i % 3 == 1) c.joint_leaves.status[i] = 'f';
    if (i % 5 == 2) c.joint_leaves.status[i] = 'u';
  }
  const CertifiedRegion region(c);
  EXPECT_EQ(region.num_leaves(), static_cast<int>(c.joint_leaves.path.size()));
  for (std::size_t i = 0; i < c.joint_leaves.path.size(); ++i) {
    const Vector6d q = LeafMidpoint(c, c.joint_leaves.path[i]);
    const RegionStatus want =
        c.joint_leaves.status[i] == 'p' ? RegionStatus::kInside : RegionStatus::kUnprovedLeaf;
    EXPECT_EQ(region.CheckJoints(q), want) << "leaf " << i << " path " << c.joint_leaves.path[i];
  }
}

TEST(CertifiedRegion, OutsideTheBoxTheErrorBoundOrTheReferenceStep) {
  const lyapunov::Certificate c = Small();
  const CertifiedRegion region(c);
  Vector6d q = LeafMidpoint(c, c.joint_leaves.path[0]);
  ASSERT_EQ(region.Check(q, 0.0, 0.0), RegionStatus::kInside);
  const double E = c.region.error_max_m;
  EXPECT_EQ(region.Check(q, E, 0.0), RegionStatus::kInside);
  EXPECT_EQ(region.Check(q, std::nextafter(E, 1.0), 0.0), RegionStatus::kErrorMax);
  if (std::isfinite(c.region.G_max_m)) {
    EXPECT_EQ(region.Check(q, 0.0, 2.0 * c.region.G_max_m), RegionStatus::kReferenceStep);
  }
  // Joint 1 is held fixed by the proof (σ_min does not depend on it): any value is inside.
  Vector6d q1 = q;
  q1[0] = 100.0;
  EXPECT_EQ(region.CheckJoints(q1), RegionStatus::kInside);
  for (int j : c.branched_joints) {
    Vector6d out = q;
    out[j] = c.region.q_max_rad[j] + 1e-9;
    EXPECT_EQ(region.CheckJoints(out), RegionStatus::kJointBox) << "joint " << j;
    out[j] = c.region.q_min_rad[j] - 1e-9;
    EXPECT_EQ(region.CheckJoints(out), RegionStatus::kJointBox) << "joint " << j;
  }
  Vector6d nan = q;
  nan[c.branched_joints[0]] = std::nan("");
  EXPECT_EQ(region.CheckJoints(nan), RegionStatus::kJointBox);
}

TEST(CertifiedRegion, MalformedLeavesAreRefusedNamingTheField) {
  lyapunov::Certificate c = Small();
  c.joint_leaves.path.push_back(c.joint_leaves.path[0] + "0");  // below a leaf
  c.joint_leaves.status.push_back('p');
  EXPECT_THROW(CertifiedRegion{c}, std::invalid_argument);
  lyapunov::Certificate d = Small();
  d.joint_leaves.status.pop_back();
  try {
    CertifiedRegion r(d);
    ADD_FAILURE() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("search.joints.leaves.status"), std::string::npos);
  }
}

}  // namespace region_test

}  // namespace
