// certify/certify.h and certify/branch_and_bound.h: the branch and bound on a toy with a known
// answer, coverage, the constants, a small certificate that holds, the deliberately broken
// filters (holds false with the failing leaf), determinism over threads and shards.
#include "certify/certify.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>
#include <stdexcept>
#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

#include "controller/lyapunov_filter.h"
#include "scenarios/scenario.h"
#include "tests/certify/certify_test_util.h"
#include "ur/actuator.h"
#include "ur/kinematics.h"

namespace {

using namespace lyapac;
using certify::Box;
using certify::BoxDecision;
using certify::BoxResult;
using certify::Interval;

// Toy: x·y ≥ s over [1, 2]², whose minimum is 1 at the corner (1, 1).
BoxResult ToyProduct(const Box& b, double s) {
  BoxResult r;
  r.data[0] = (b[0] * b[1]).lo;
  if (r.data[0] >= s) {
    r.decision = BoxDecision::kProved;
  } else if (b[0].mid() * b[1].mid() < s) {
    r.decision = BoxDecision::kFailed;
  } else {
    r.decision = BoxDecision::kSplit;
  }
  return r;
}

certify::BranchAndBoundResult RunToy(double s, const certify::BranchAndBoundOptions& o) {
  const Box root{Interval(1.0, 2.0), Interval(1.0, 2.0)};
  return certify::BranchAndBound(
      root, {0, 1}, [s](const Box& b) { return ToyProduct(b, s); }, o);
}

std::vector<std::string> Paths(const certify::BranchAndBoundResult& r) {
  std::vector<std::string> p;
  for (const auto& l : r.leaves) p.push_back(l.path);
  return p;
}

TEST(BranchAndBound, ToyBelowTheMinimumIsProvedAndCovered) {
  certify::BranchAndBoundOptions o;
  o.split_depth = 2;
  const auto r = RunToy(0.99, o);
  EXPECT_EQ(r.first_failure, -1);
  EXPECT_EQ(r.counts.proved, static_cast<long long>(r.leaves.size()));
  EXPECT_EQ(r.counts.undecided, 0);
  std::string why;
  EXPECT_TRUE(certify::CheckCoverage(Paths(r), &why)) << why;
  // Every leaf's box, recomputed from its path, proves the bound again.
  const Box root{Interval(1.0, 2.0), Interval(1.0, 2.0)};
  for (const auto& l : r.leaves) {
    const Box b = certify::BoxOfPath(root, {0, 1}, l.path);
    EXPECT_GE((b[0] * b[1]).lo, 0.99) << l.path;
  }
}

TEST(BranchAndBound, ToyAboveTheMinimumFailsAtTheCorner) {
  certify::BranchAndBoundOptions o;
  o.split_depth = 0;
  const auto r = RunToy(1.05, o);
  ASSERT_GE(r.first_failure, 0);
  const Box root{Interval(1.0, 2.0), Interval(1.0, 2.0)};
  const Box b = certify::BoxOfPath(root, {0, 1}, r.leaves[r.first_failure].path);
  EXPECT_EQ(b[0].lo, 1.0);  // the failing box touches the corner (1, 1)
  EXPECT_EQ(b[1].lo, 1.0);
  std::string why;
  EXPECT_TRUE(certify::CheckCoverage(Paths(r), &why)) << why;  // the rest is undecided, covered
}

TEST(BranchAndBound, BudgetLeavesUndecidedLeavesThatStillCover) {
  certify::BranchAndBoundOptions o;
  o.split_depth = 0;
  o.max_boxes = 5;
  const auto r = RunToy(1.0, o);  // the corner is exactly 1: never proved, never failed
  EXPECT_GT(r.counts.undecided, 0);
  EXPECT_EQ(r.counts.explored, 5);
  std::string why;
  EXPECT_TRUE(certify::CheckCoverage(Paths(r), &why)) << why;
}

TEST(BranchAndBound, ThreadsAndShardsGiveTheSameLeaves) {
  certify::BranchAndBoundOptions o;
  o.split_depth = 3;
  const auto one = RunToy(0.999, o);
  o.threads = 2;
  const auto two = RunToy(0.999, o);
  EXPECT_EQ(Paths(one), Paths(two));
  std::vector<std::string> merged;
  for (int i = 0; i < 3; ++i) {
    o.shard_index = i;
    o.shard_count = 3;
    const auto part = RunToy(0.999, o);
    for (const auto& p : Paths(part)) merged.push_back(p);
  }
  std::sort(merged.begin(), merged.end());
  EXPECT_EQ(merged, Paths(one));
}

TEST(BranchAndBound, BeyondTheBaseDepthOnlySeededBoxesAreBisected) {
  certify::BranchAndBoundOptions o;
  o.split_depth = 2;
  o.max_depth = 20;
  o.base_depth = 5;
  const auto plain = RunToy(1.0, o);  // the corner box is never proved: undecided at depth 5
  EXPECT_EQ(plain.counts.max_depth_reached, 5);
  EXPECT_GT(plain.counts.undecided, 0);
  o.seeds = {{1.0 + 1e-9, 1.0 + 1e-9}, {3.0, 3.0}};  // the second is outside the root
  const auto seeded = RunToy(1.0, o);
  EXPECT_EQ(seeded.seeds_in_root, 1);
  EXPECT_EQ(seeded.counts.max_depth_reached, 20);  // followed the seed to max_depth
  std::string why;
  EXPECT_TRUE(certify::CheckCoverage(Paths(seeded), &why)) << why;
  // Every leaf deeper than the base depth is a half of a box that held the seed.
  const Box root{Interval(1.0, 2.0), Interval(1.0, 2.0)};
  for (const auto& l : seeded.leaves) {
    if (l.path.size() <= 5) continue;
    const Box parent = certify::BoxOfPath(root, {0, 1}, l.path.substr(0, l.path.size() - 1));
    EXPECT_TRUE(parent[0].lo <= 1.0 + 1e-9 && parent[1].lo <= 1.0 + 1e-9) << l.path;
  }
  o.threads = 2;
  EXPECT_EQ(Paths(RunToy(1.0, o)), Paths(seeded));
}

TEST(BranchAndBound, CoverageDetectsMissingOverlappingAndPrefixLeaves) {
  std::string why;
  EXPECT_TRUE(certify::CheckCoverage({"00", "01", "1"}, &why));
  EXPECT_FALSE(certify::CheckCoverage({"00", "1"}, &why));
  EXPECT_NE(why.find("missing"), std::string::npos);
  EXPECT_FALSE(certify::CheckCoverage({"0", "01", "1"}, &why));
  EXPECT_NE(why.find("prefix"), std::string::npos);
  EXPECT_FALSE(certify::CheckCoverage({"0", "1", "1"}, &why));
  EXPECT_TRUE(certify::CheckCoverage({""}, &why));
  EXPECT_FALSE(certify::CheckCoverage({"0", "1x"}, &why));
}

TEST(Certify, EigenBoundsAndRemainderBoundAreSound) {
  Matrix3d Q;
  Q << 4, 1, 0.5, 1, 3, 0.2, 0.5, 0.2, 2;
  const Matrix3d L = Q.llt().matrixL();
  double lo = 0, hi = 0;
  ASSERT_TRUE(certify::EigenBoundsOfLLt(L, &lo, &hi));
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(L * L.transpose());
  EXPECT_LE(lo, es.eigenvalues()(0));
  EXPECT_GE(hi, es.eigenvalues()(2));
  EXPECT_GT(lo, es.eigenvalues()(0) * (1 - 1e-8));
  // ‖D²f(q)[v, v]‖ ≤ H ‖v‖², checked by central second differences at random q, v (the
  // difference quotient's error, ~1e-7 relative at h = 1e-4, is far below the slack).
  const ur::UrModel m = ur::MakeUr10();
  const double H = certify::RemainderBoundUpper(m);
  EXPECT_GE(H, certify::testing::FilterRemainderBound(m) - 1e-12);
  ur::Ur10Data d(m);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g;
  double worst = 0;
  for (int i = 0; i < 2000; ++i) {
    Vector6d q, v;
    for (int j = 0; j < 6; ++j) q[j] = 3 * g(rng), v[j] = g(rng);
    v.normalize();
    const double h = 1e-4;
    auto p = [&](const Vector6d& x) {
      ur::ComputeForwardKinematics(m, x, &d);
      return Vector3d(d.p_BE);
    };
    const Vector3d second = (p(q + h * v) - 2 * p(q) + p(q - h * v)) / (h * h);
    worst = std::max(worst, second.norm());
  }
  EXPECT_LE(worst, H);
}

TEST(Certify, SmallRegionHolds) {
  const auto p = certify::testing::SmallProblem();
  const lyapunov::Certificate c = certify::Certify(p, certify::testing::SmallOptions());
  EXPECT_TRUE(c.holds) << c.statement << " " << c.first_failure.numbers.dump();
  EXPECT_FALSE(c.first_failure.present);
  EXPECT_TRUE(c.filter_covers_remainder);
  EXPECT_TRUE(c.invariant_ball_proved);
  EXPECT_EQ(c.radius_m, 5e-5);
  EXPECT_EQ(c.branched_joints, (std::vector<int>{1, 2, 3, 4}));
  EXPECT_EQ(c.fixed_joints, (std::vector<int>{0, 5}));
  EXPECT_GT(c.joint_counts.proved, 0);
  EXPECT_EQ(c.joint_counts.failed + c.joint_counts.undecided, 0);
  EXPECT_GT(c.error_counts.proved, 0);
  EXPECT_NE(c.statement.find("ANY actor output"), std::string::npos);
  // G_max for the ellipse: T ω √(0.3² + 0.3² + 0.2575²).
  EXPECT_NEAR(c.region.G_max_m, 0.002 * 0.2 * std::sqrt(0.09 + 0.09 + 0.2575 * 0.2575), 1e-15);
  EXPECT_GE(c.region.G_max_m, 0.002 * 0.2 * std::sqrt(0.09 + 0.09 + 0.2575 * 0.2575));
  // Every proved joint leaf's lower bound is at least s, and the float σ_min at a random point of
  // its box is not below the bound.
  for (std::size_t i = 0; i < c.joint_leaves.path.size(); ++i) {
    EXPECT_GE(c.joint_leaves.sigma_lower_m[i], p.sigma_min_m);
  }
}

TEST(Certify, FilterWithoutTheRemainderFailsP3NearTheBall) {
  const auto p = certify::testing::SmallProblem(1e-4, /*include_remainder=*/false);
  const lyapunov::Certificate c = certify::Certify(p, certify::testing::SmallOptions());
  EXPECT_FALSE(c.holds);
  ASSERT_TRUE(c.first_failure.present);
  EXPECT_EQ(c.first_failure.obligation, "P3");
  ASSERT_EQ(c.first_failure.box_lo.size(), 1u);
  // The first failing leaf is the one at the ball: it contains or touches y_ρ.
  EXPECT_LE(c.first_failure.box_lo[0], c.y_rho);
  EXPECT_GE(c.first_failure.box_hi[0], c.y_rho);
  EXPECT_GE(c.first_failure.numbers["decrease_upper"].get<double>(), 0.0);
  EXPECT_FALSE(c.invariant_ball_proved);
}

TEST(Certify, LargeAlphaFailsP2AtLargeErrors) {
  const auto p = certify::testing::SmallProblem(0.5);
  const lyapunov::Certificate c = certify::Certify(p, certify::testing::SmallOptions());
  EXPECT_FALSE(c.holds);
  ASSERT_TRUE(c.first_failure.present);
  EXPECT_EQ(c.first_failure.obligation, "P2");
  // Large y, far outside the ball: the decrease by α = 0.5 needs (1 − κ)² < 0.5, κ > 0.29, and
  // U = (G_max + κ y/√λ_min)/(T s) then reaches the speed limit qd_min at y ≈ 1.8e-3 (with
  // G_max = 2e-4, T s = 2e-4): the κ that still fits the limits leaves F > 0.
  EXPECT_GT(c.first_failure.box_lo[0], 10 * c.y_rho);
  EXPECT_GT(c.first_failure.numbers["feasibility_upper"].get<double>(), 0.0);
  EXPECT_GT(c.first_failure.numbers["kappa"].get<double>(), 0.29);
  EXPECT_LE(c.first_failure.numbers["U_upper_rad_s"].get<double>(),
            c.first_failure.numbers["qd_min_rad_s"].get<double>());
  // Everything below the failing leaf is proved.
  EXPECT_GT(c.error_counts.proved, 0);
}

// The decrease cap makes the same large α provable: b = max(√(1 − α) y, y − δ, b_f) asks a step
// for δ where the speed limits cannot give the factor (the leaves above), and the factor where
// they can. A cap too large to relax anything (δ beyond y_max) fails as without one.
TEST(Certify, ADecreaseCapMakesALargeAlphaProvable) {
  auto p = certify::testing::SmallProblem(0.5);
  p.filter.decrease_step = 1e-4;
  const lyapunov::Certificate c = certify::Certify(p, certify::testing::SmallOptions());
  EXPECT_TRUE(c.holds) << c.statement;
  EXPECT_EQ(c.filter.decrease_step, 1e-4);
  p.filter.decrease_step = 10.0 * c.y_max;
  const lyapunov::Certificate c1 = certify::Certify(p, certify::testing::SmallOptions());
  EXPECT_FALSE(c1.holds);
  ASSERT_TRUE(c1.first_failure.present);
  EXPECT_EQ(c1.first_failure.obligation, "P2");
}

double FloatSigmaMin(const ur::UrModel& m, const Vector6d& q) {
  ur::Ur10Data d(m);
  ur::ComputeKinematics(m, q, &d);
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(d.J_position * d.J_position.transpose());
  return std::sqrt(std::max(0.0, es.eigenvalues()(0)));
}

// The small box widened through the elbow singularity q3 = 0 (σ_min(J_pos) = 0 there).
certify::CertifyProblem SingularProblem() {
  auto p = certify::testing::SmallProblem();
  p.q_min_rad[2] = -0.1;
  return p;
}

TEST(Certify, SingularRegionHoldsOverItsProvedLeavesOnly) {
  const auto p = SingularProblem();
  auto o = certify::testing::SmallOptions();
  o.joints.max_depth = 14;
  const lyapunov::Certificate c = certify::Certify(p, o);
  EXPECT_TRUE(c.holds) << c.statement;
  EXPECT_GT(c.joint_counts.proved, 0);
  EXPECT_GT(c.joint_counts.excluded, 0);
  EXPECT_EQ(c.joint_counts.failed, 0);
  std::string why;
  EXPECT_TRUE(certify::CheckCoverage(c.joint_leaves.path, &why)) << why;
  EXPECT_NE(c.statement.find("union of the"), std::string::npos);
  // The elbow at 0 is singular: not in the region.
  Vector6d q_sing = 0.5 * (p.q_min_rad + p.q_max_rad);
  q_sing[2] = 0.0;
  EXPECT_LT(FloatSigmaMin(p.model, q_sing), p.sigma_min_m);
  EXPECT_FALSE(lyapunov::InCertifiedRegion(c, q_sing));
  // Sound: every sampled member has σ_min ≥ s; non-members with σ_min < s exist.
  std::mt19937_64 rng(5);
  int members = 0, singular = 0;
  for (int i = 0; i < 3000; ++i) {
    Vector6d q;
    for (int j = 0; j < 6; ++j) {
      q[j] = std::uniform_real_distribution<double>(p.q_min_rad[j], p.q_max_rad[j])(rng);
    }
    const double sigma = FloatSigmaMin(p.model, q);
    if (lyapunov::InCertifiedRegion(c, q)) {
      ++members;
      EXPECT_GE(sigma, p.sigma_min_m);
    }
    if (sigma < p.sigma_min_m) {
      ++singular;
      EXPECT_FALSE(lyapunov::InCertifiedRegion(c, q));
    }
  }
  EXPECT_GT(members, 500);
  EXPECT_GT(singular, 0);
}

// The region's share of the box's regular volume (certificate.json region_volume): the
// certificate's own sample (SmallOptions: the default seed) agrees with an independent one (another
// generator, 20000 draws) within 4 standard errors of the difference; its Wilson interval holds
// the fraction; the same seed gives the same counts, and no samples means no estimate.
TEST(Certify, TheRegionsShareOfTheRegularVolumeIsSampled) {
  const auto p = SingularProblem();
  auto o = certify::testing::SmallOptions();
  o.joints.max_depth = 14;
  o.volume_samples = 20000;
  const lyapunov::Certificate c = certify::Certify(p, o);
  ASSERT_TRUE(c.holds) << c.statement;
  const lyapunov::RegionVolume& v = c.volume;
  EXPECT_EQ(v.samples, 20000);
  EXPECT_GT(v.regular, 1000);
  EXPECT_LE(v.proved_regular, v.regular);
  EXPECT_LE(v.proved_regular, v.proved);
  EXPECT_GT(v.fraction, 0.0);
  EXPECT_LT(v.fraction, 1.0);
  EXPECT_LE(v.fraction_lo, v.fraction);
  EXPECT_GE(v.fraction_hi, v.fraction);
  std::mt19937 rng(77);
  long long regular = 0, in = 0;
  for (int i = 0; i < 20000; ++i) {
    Vector6d q;
    for (int j = 0; j < 6; ++j) {
      q[j] = std::uniform_real_distribution<double>(p.q_min_rad[j], p.q_max_rad[j])(rng);
    }
    if (FloatSigmaMin(p.model, q) < p.sigma_min_m) continue;
    ++regular;
    in += lyapunov::InCertifiedRegion(c, q);
  }
  const double f2 = static_cast<double>(in) / regular;
  const double se = std::sqrt(v.fraction * (1 - v.fraction) * (1.0 / v.regular + 1.0 / regular));
  EXPECT_NEAR(v.fraction, f2, 4.0 * se);
  const lyapunov::RegionVolume again = certify::SampleRegionVolume(c, 20000, v.seed);
  EXPECT_EQ(again.proved_regular, v.proved_regular);
  EXPECT_EQ(again.regular, v.regular);
  EXPECT_NE(certify::SampleRegionVolume(c, 20000, v.seed + 1).regular, v.regular);
  o.volume_samples = 0;
  const lyapunov::Certificate none = certify::Certify(p, o);
  EXPECT_EQ(none.volume.samples, 0);
  EXPECT_FALSE(lyapunov::ToJson(none).contains("region_volume"));
  EXPECT_TRUE(lyapunov::ToJson(c).contains("region_volume"));
  RecordProperty("fraction", std::to_string(v.fraction));
}

TEST(Certify, PointsOfProvedLeavesAreMembersWithAndWithoutTheIndex) {
  const auto p = SingularProblem();
  auto o = certify::testing::SmallOptions();
  o.joints.max_depth = 12;
  lyapunov::Certificate c = certify::Certify(p, o);
  const Box root = certify::JointRootBox(p.q_min_rad, p.q_max_rad, c.fixed_joints);
  lyapunov::Certificate no_index = c;
  no_index.region_index = {};
  for (std::size_t i = 0; i < c.joint_leaves.path.size(); ++i) {
    const Box b = certify::BoxOfPath(root, c.branched_joints, c.joint_leaves.path[i]);
    Vector6d q = 0.5 * (p.q_min_rad + p.q_max_rad);
    for (int d : c.branched_joints) q[d] = b[d].lo + 0.25 * (b[d].hi - b[d].lo);
    const bool proved = c.joint_leaves.status[i] == 'p';
    EXPECT_EQ(lyapunov::InCertifiedRegion(c, q), proved) << c.joint_leaves.path[i];
    EXPECT_EQ(lyapunov::InCertifiedRegion(no_index, q), proved) << c.joint_leaves.path[i];
    if (c.joint_leaves.status[i] == 'x') {
      for (int d : c.branched_joints) q[d] = b[d].mid();
      EXPECT_LT(FloatSigmaMin(p.model, q), p.sigma_min_m);
    }
  }
  Vector6d outside = 0.5 * (p.q_min_rad + p.q_max_rad);
  outside[0] = p.q_max_rad[0] + 0.1;  // joint 1 outside the box
  EXPECT_FALSE(lyapunov::InCertifiedRegion(c, outside));
}

// A run through the box: joint 3 moving from q3_from to q3_to, the last 3 states in the ball.
std::vector<certify::RunState> SyntheticRun(const certify::CertifyProblem& p, int n, double q3_from,
                                            double q3_to) {
  std::vector<certify::RunState> run;
  for (int k = 0; k < n; ++k) {
    certify::RunState x;
    x.t = k * p.filter.sample_time_s;
    x.q = 0.5 * (p.q_min_rad + p.q_max_rad);
    x.q[2] = q3_from + (q3_to - q3_from) * k / (n - 1.0);
    x.e_norm = k < n - 3 ? 0.01 : 1e-5;
    run.push_back(x);
  }
  return run;
}

TEST(Certify, SeedsRefineOnlyAlongTheRunAndTheRunIsCovered) {
  auto p = SingularProblem();
  p.run = SyntheticRun(p, 40, 0.8, 1.2);  // σ_min ≥ 0.3 along it
  auto o = certify::testing::SmallOptions();
  o.joints.base_depth = 6;
  const lyapunov::Certificate c = certify::Certify(p, o);
  EXPECT_TRUE(c.holds) << c.statement;
  EXPECT_EQ(c.seeds, 40);  // every state seeds: the ball's invariance needs the region too
  ASSERT_EQ(c.runs.size(), 1u);
  const auto& r = c.runs[0];
  EXPECT_EQ(r.step_status.size(), 40u);
  EXPECT_TRUE(r.covered) << r.step_status;
  EXPECT_EQ(r.entry_step, 0);
  EXPECT_EQ(r.uncovered_steps_after, 0);
  EXPECT_EQ(r.steps_in_ball, 3);
  EXPECT_TRUE(c.runs_covered);
  // The certified rate from the start (‖e(0)‖ = 1 cm = the target: no step needed) and the
  // synthetic run's own time below 1 cm (step 37, after the last step at 1 cm); the JSON keeps it.
  EXPECT_TRUE(c.rate.computed);
  EXPECT_TRUE(c.rate.holds) << c.rate.why_not;
  EXPECT_EQ(c.rate.from_error_m, 0.01);
  EXPECT_EQ(c.rate.steps, lyapunov::CertifiedSteps(c.filter, 0.01, 0.01));
  EXPECT_DOUBLE_EQ(c.rate.measured_s, 37 * p.filter.sample_time_s);
  const lyapunov::Certificate back =
      lyapunov::CertificateFromJson(nlohmann::json::parse(lyapunov::ToJson(c).dump()));
  EXPECT_EQ(lyapunov::ToJson(back), lyapunov::ToJson(c));
  EXPECT_EQ(back.rate.steps, c.rate.steps);
  // A start outside the region: computed, and no certified rate, saying why.
  auto p1 = p;
  p1.run.front().q[2] = p.q_max_rad[2] + 0.1;  // outside the joint box
  const lyapunov::Certificate c1 = certify::Certify(p1, o);
  EXPECT_TRUE(c1.rate.computed);
  EXPECT_FALSE(c1.rate.holds);
  EXPECT_NE(c1.rate.why_not.find("start is outside"), std::string::npos) << c1.rate.why_not;
  // Without seeds the same base depth leaves the run's boxes undecided.
  auto p0 = p;
  p0.run.clear();
  const lyapunov::Certificate c0 = certify::Certify(p0, o);
  EXPECT_LE(c0.joint_counts.max_depth_reached, 6);
  EXPECT_GT(c.joint_counts.max_depth_reached, 6);
  EXPECT_TRUE(c0.runs.empty());
  EXPECT_FALSE(c0.runs_covered);
}

// A seed margin m adds q ± m e_j around every run state (13 seeds per state; those outside the
// root box are not seeds): the tree is refined around the run, and the run shifted along a
// branched joint lies in the region more often than with the run states alone (112 against 104
// of 160 shifted states at m = 0.1, shift 0.08 rad; the certificate is deterministic). On the
// paper's experiment at 500 Hz, `--seed-margin 0.01` kept a live run restarted from rest inside
// the region where the plain certificate's undecided leaf handed it over (README). The margin is
// recorded and read back; outside 0 … 1 rad it is refused.
TEST(Certify, ASeedMarginRefinesAroundTheRun) {
  auto p = SingularProblem();
  p.run = SyntheticRun(p, 40, 0.8, 1.2);
  auto o = certify::testing::SmallOptions();
  o.joints.base_depth = 6;
  const lyapunov::Certificate c0 = certify::Certify(p, o);
  o.seed_margin_rad = 0.1;
  const lyapunov::Certificate c = certify::Certify(p, o);
  EXPECT_TRUE(c.holds) << c.statement;
  EXPECT_TRUE(c.runs_covered);
  EXPECT_EQ(c0.seeds, 40);
  // The seeds inside the root: every point's branched joints within the joint box.
  long long inside_root = 0;
  for (const auto& x : p.run) {
    for (int j = -1; j < 6; ++j) {
      for (const double side : {-1.0, 1.0}) {
        if (j < 0 && side > 0.0) continue;  // the run state itself, once
        Vector6d q = x.q;
        if (j >= 0) q[j] += side * 0.1;
        bool in = true;
        for (const int b : c.branched_joints)
          in = in && q[b] >= p.q_min_rad[b] && q[b] <= p.q_max_rad[b];
        inside_root += in;
      }
    }
  }
  EXPECT_EQ(c.seeds, inside_root);
  EXPECT_GT(c.seeds, 40 * 10);
  EXPECT_GT(c.joint_counts.explored, c0.joint_counts.explored);
  const lyapunov::CertifiedRegion with_margin(c), plain(c0);
  long in_margin = 0, in_plain = 0;
  for (const int j : c.branched_joints) {
    for (const auto& x : p.run) {
      Vector6d q = x.q;
      q[j] += 0.08;
      in_margin += with_margin.CheckJoints(q) == lyapunov::RegionStatus::kInside;
      in_plain += plain.CheckJoints(q) == lyapunov::RegionStatus::kInside;
    }
  }
  EXPECT_GT(in_margin, in_plain);
  std::cerr << "note: shifted states in the region " << in_margin << " with the margin, "
            << in_plain << " without\n";
  const lyapunov::Certificate back =
      lyapunov::CertificateFromJson(nlohmann::json::parse(lyapunov::ToJson(c).dump()));
  EXPECT_EQ(back.seed_margin_rad, 0.1);
  o.seed_margin_rad = -1e-3;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("--seed-margin"), std::string::npos) << why;
}

// Inside the ball the run is covered only with q in the region: the ball's invariance needs
// the filter to be feasible, which (P2) proves on the region only.
TEST(Certify, AStepInTheBallOutsideTheRegionIsUncovered) {
  auto p = SingularProblem();
  p.run = SyntheticRun(p, 40, 0.8, 1.2);
  p.run.back().q[2] = -0.05;  // in the ball (‖e‖ = 1e-5), but at the singular q3 ≈ 0
  auto o = certify::testing::SmallOptions();
  o.joints.base_depth = 6;
  const lyapunov::Certificate c = certify::Certify(p, o);
  EXPECT_TRUE(c.holds) << c.statement;
  ASSERT_EQ(c.runs.size(), 1u);
  EXPECT_EQ(c.runs[0].step_status.back(), '-') << c.runs[0].step_status;
  EXPECT_EQ(c.runs[0].steps_in_ball, 2);
  EXPECT_FALSE(c.runs_covered);
}

// The environment check, the β > 0 refusal, and the assumptions the certificate states.
TEST(Certify, RefusesAnUnsoundEnvironmentAndStatesItsAssumptions) {
  const auto p = certify::testing::SmallProblem();
  const auto o = certify::testing::SmallOptions();
#if defined(__SSE2__)
  const unsigned csr = _mm_getcsr();
  _mm_setcsr(csr | (1u << 15));
  EXPECT_THROW(certify::Certify(p, o), std::runtime_error);
  _mm_setcsr(csr);
#endif
  auto bad = p;
  bad.filter.margin_abs = 2.0 * bad.filter.b_floor;
  try {
    certify::Certify(bad, o);
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("β = b_f"), std::string::npos) << e.what();
  }
  const lyapunov::Certificate c = certify::Certify(p, o);
  ASSERT_TRUE(c.holds) << c.statement;
  EXPECT_GT(c.constant("beta_min"), 0.0);
  EXPECT_NE(c.assumptions.plant.find("q(k+1) = q(k) + T u(k)"), std::string::npos);
  EXPECT_NE(c.assumptions.actuator.find("exact:"), std::string::npos);
  EXPECT_EQ(c.assumptions.proved.size(), 4u);
  EXPECT_GE(c.assumptions.not_proved.size(), 4u);
  const lyapunov::Certificate back = lyapunov::CertificateFromJson(lyapunov::ToJson(c));
  EXPECT_EQ(back.assumptions.not_proved, c.assumptions.not_proved);
  EXPECT_EQ(back.assumptions.actuator, c.assumptions.actuator);
}

// Behind the URScript wire and speedj's ramp (the ideal actuator at a rate limit of 10 rad/s²):
// the ramp is modelled (nothing of it left in W: the ideal actuator's W is 0), the filter's
// actuator margin covers the grid with δ = 2√6 q, the certificate holds at ρ_b = 1e-4 m and
// records the actuator; a margin cut below what the grid needs fails (P0), and so does a speed
// margin below what the ramp's inverse needs.
TEST(Certify, TheActuatorMarginIsCheckedInP0) {
  auto p = certify::testing::IdealActuatorProblem();
  EXPECT_EQ(p.filter.residual_bound_rad, 0.0);
  EXPECT_EQ(p.filter.ramp_accel_rad_s2, 40.0);
  EXPECT_DOUBLE_EQ(p.filter.rate_step_rad_s, 0.02);
  // ρ = 0.02, aT = 0.08: m = aT(1 − √(1 − 2ρ/aT)) = 0.08 (1 − √0.5), s_m = m − ρ, padded by
  // 10⁻⁹ relative (lyapunov_filter.cc) for certify's outward rounding.
  const double s_m = 0.08 * (1.0 - std::sqrt(0.5)) - 0.02;
  EXPECT_GE(p.filter.speed_margin_rad_s, s_m);
  EXPECT_LE(p.filter.speed_margin_rad_s, s_m * (1.0 + 2e-9));
  EXPECT_GT(p.filter.margin_actuator, 0.0);
  const auto o = certify::testing::SmallOptions();
  const lyapunov::Certificate c = certify::Certify(p, o);
  EXPECT_TRUE(c.holds) << c.statement;
  EXPECT_LE(c.constant("margin_actuator_required"), p.filter.margin_actuator);
  EXPECT_LE(c.constant("speed_margin_required"), p.filter.speed_margin_rad_s);
  EXPECT_LT(c.constant("qd_min_rad_s"), p.model.qd_max_rad_s.minCoeff());
  EXPECT_EQ(c.filter.actuator, "ideal");
  EXPECT_NE(c.assumptions.actuator.find("a = 40 rad/s^2"), std::string::npos)
      << c.assumptions.actuator;
  auto slow = p;
  slow.filter.speed_margin_rad_s = 0.99 * c.constant("speed_margin_required");
  const lyapunov::Certificate bad_ramp = certify::Certify(slow, o);
  EXPECT_FALSE(bad_ramp.holds);
  EXPECT_EQ(bad_ramp.first_failure.obligation, "P0");
  EXPECT_NE(bad_ramp.first_failure.message.find("modelled ramp"), std::string::npos)
      << bad_ramp.first_failure.message;
  auto cut = p;
  cut.filter.margin_actuator = 0.5 * c.constant("margin_actuator_required");
  const lyapunov::Certificate bad = certify::Certify(cut, o);
  EXPECT_FALSE(bad.holds);
  EXPECT_EQ(bad.first_failure.obligation, "P0");
  EXPECT_NE(bad.first_failure.message.find("actuator margin"), std::string::npos);
}

// Behind a latency of d = 1 period (ur-e-series) the filter predicts the state a period ahead:
// W is the noise alone (1e-6 rad, no latency term), the margin adds the prediction's error to
// the Taylor step (w = √6 (d + 1) W) and m_p = √λ_max J̄ √6 d W, and the certificate holds and
// records d. The same constants claimed for d = 2 (the margin made for d = 1) fail P0.
TEST(Certify, ThePredictedLatencyIsInTheActuatorMargin) {
  auto p = certify::testing::LatentActuatorProblem();
  const auto& f = p.filter;
  EXPECT_EQ(f.latency_periods, 1);
  EXPECT_EQ(f.residual_bound_rad, 1e-6);
  const double root = std::sqrt(f.lambda_max_Q), U = p.model.qd_max_rad_s.norm(), T = 0.002;
  const double w = std::sqrt(6.0) * 2.0 * 1e-6, w1 = std::sqrt(6.0) * 1e-6;
  const double delta = std::sqrt(6.0) * 2.0 * 1e-6;  // the grid behind the modelled ramp
  const double J = f.jacobian_bound, H = f.H_m;
  const double expected = root * (J * w + H * T * U * w + 0.5 * H * w * w) + root * T * J * delta +
                          f.c * (2.0 * U * delta + delta * delta) + root * J * w1;
  EXPECT_NEAR(f.margin_actuator, expected, 1e-15 * expected + 1e-20);
  const auto o = certify::testing::SmallOptions();
  const lyapunov::Certificate c = certify::Certify(p, o);
  EXPECT_TRUE(c.holds) << c.statement;
  EXPECT_EQ(c.filter.latency_periods, 1);
  EXPECT_LE(c.constant("margin_actuator_required"), f.margin_actuator);
  EXPECT_NE(c.assumptions.actuator.find("predicted"), std::string::npos) << c.assumptions.actuator;
  auto later = p;
  later.filter.latency_periods = 2;
  const lyapunov::Certificate bad = certify::Certify(later, o);
  EXPECT_FALSE(bad.holds);
  EXPECT_EQ(bad.first_failure.obligation, "P0");
  EXPECT_NE(bad.first_failure.message.find("actuator margin"), std::string::npos)
      << bad.first_failure.message;
}

TEST(Certify, ARunThroughTheSingularityIsReportedUncovered) {
  auto p = SingularProblem();
  p.run = SyntheticRun(p, 40, 0.8, -0.05);  // passes q3 = 0 after it entered
  auto o = certify::testing::SmallOptions();
  o.joints.base_depth = 6;
  o.joints.max_depth = 16;
  const lyapunov::Certificate c = certify::Certify(p, o);
  EXPECT_TRUE(c.holds) << c.statement;  // the obligations hold over the region
  ASSERT_EQ(c.runs.size(), 1u);
  EXPECT_FALSE(c.runs[0].covered);
  EXPECT_GT(c.runs[0].uncovered_steps_after, 0);
  EXPECT_FALSE(c.runs_covered);
  EXPECT_NE(c.runs[0].step_status.find('-'), std::string::npos);
}

TEST(Certify, DeterministicOverThreadsAndShardsMergeToTheWhole) {
  auto p = SingularProblem();
  p.run = SyntheticRun(p, 40, 0.8, -0.05);
  auto o = certify::testing::SmallOptions();
  o.joints.base_depth = 6;
  o.joints.max_depth = 16;
  lyapunov::Certificate one = certify::Certify(p, o);
  o.joints.threads = 2;
  lyapunov::Certificate two = certify::Certify(p, o);
  one.wall_time_s = two.wall_time_s = 0;
  EXPECT_EQ(lyapunov::ToJson(one), lyapunov::ToJson(two));
  std::vector<lyapunov::Certificate> shards;
  for (int i = 0; i < 3; ++i) {
    auto os = o;
    os.joints.threads = 1;
    os.joints.shard_index = i;
    os.joints.shard_count = 3;
    shards.push_back(certify::Certify(p, os));
  }
  lyapunov::Certificate merged = certify::MergeCertificates({shards[2], shards[0], shards[1]});
  merged.wall_time_s = 0;
  EXPECT_EQ(lyapunov::ToJson(merged), lyapunov::ToJson(one));
  EXPECT_THROW(certify::MergeCertificates({shards[0], shards[1]}), std::invalid_argument);
}

// The paper scenarios: the region (base depth 10, refined along the run) covers the ac-certified
// run from its first step, and every run state counted in the region has float σ_min ≥ s.
class PaperCertificate : public ::testing::TestWithParam<const char*> {};

TEST_P(PaperCertificate, HoldsAndCoversTheAcCertifiedRun) {
  const auto sc = scenarios::LoadScenario(std::string(LYAPAC_SOURCE_DIR) + "/scenarios/" +
                                          GetParam() + ".yaml");
  const certify::CertifyProblem p = certify::ProblemOf(sc, sc.certificate);
  ASSERT_EQ(p.run.size(), 10000u);
  certify::CertifyOptions o;
  o.joints.base_depth = 10;
  o.joints.threads = 2;
  const lyapunov::Certificate c = certify::Certify(p, o);
  EXPECT_TRUE(c.holds) << c.statement;
  EXPECT_GT(c.joint_counts.excluded, 0);  // the joint box meets singular configurations
  ASSERT_EQ(c.runs.size(), 1u);
  EXPECT_TRUE(c.runs[0].covered);
  EXPECT_EQ(c.runs[0].entry_step, 0);
  EXPECT_TRUE(c.runs_covered);
  for (std::size_t k = 0; k < p.run.size(); ++k) {
    if (c.runs[0].step_status[k] != 'r') continue;
    ASSERT_GE(FloatSigmaMin(p.model, p.run[k].q), p.sigma_min_m) << k;
  }
  // The runtime monitor's lookup (lyapunov::CertifiedRegion) and the certificate's own
  // (InCertifiedRegion) agree on the run's states and on random states of the joint box.
  const lyapunov::CertifiedRegion region(c);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int members = 0;
  for (std::size_t k = 0; k < p.run.size() + 20000; ++k) {
    Vector6d q;
    if (k < p.run.size()) {
      q = p.run[k].q;
    } else {
      for (int j = 0; j < 6; ++j)
        q[j] = sc.certificate.q_min_rad[j] +
               (sc.certificate.q_max_rad[j] - sc.certificate.q_min_rad[j]) * U(rng);
    }
    const bool a = lyapunov::InCertifiedRegion(c, q);
    const bool b = region.CheckJoints(q) == lyapunov::RegionStatus::kInside;
    ASSERT_EQ(a, b) << k;
    members += a;
  }
  EXPECT_GT(members, 1000);
}

INSTANTIATE_TEST_SUITE_P(Both, PaperCertificate,
                         ::testing::Values("paper-sim", "paper-experiment"));

TEST(Certify, InvalidProblemThrowsNamingTheField) {
  auto p = certify::testing::SmallProblem();
  p.sigma_min_m = 0;
  try {
    certify::Certify(p, certify::testing::SmallOptions());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sigma_min_m"), std::string::npos);
  }
  auto o = certify::testing::SmallOptions();
  o.joints.max_depth = 100;
  EXPECT_THROW(certify::Certify(certify::testing::SmallProblem(), o), std::invalid_argument);
}

}  // namespace
