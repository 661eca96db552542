// certify/certify_check.h: the MPFI re-check passes a certificate Certify made (after a JSON round
// trip) and fails a tampered one, naming the leaf or constant; and, with formulas of its own, it
// fails a planted error in each of H, the Jacobian and (P3) that a re-check sharing the prover's
// formulas could not see.
#include "certify/certify_check.h"

#include <gtest/gtest.h>

#include <cmath>

#include "certify/certify.h"
#include "controller/lyapunov_filter.h"
#include "tests/certify/certify_test_util.h"
#include "ur/actuator.h"

namespace {

using namespace lyapac;

const lyapunov::Certificate& Small() {
  static const lyapunov::Certificate c = lyapunov::CertificateFromJson(
      nlohmann::json::parse(lyapunov::ToJson(certify::Certify(certify::testing::SmallProblem(),
                                                              certify::testing::SmallOptions()))
                                .dump()));
  return c;
}

bool HasCheckFailure(const certify::CheckSummary& s, const std::string& obligation,
                     const std::string& path = "*") {
  for (const auto& f : s.failures) {
    if (f.obligation == obligation && (path == "*" || f.path == path)) return true;
  }
  return false;
}

void SetConstant(lyapunov::Certificate* c, const std::string& name, double value) {
  for (auto& k : c->constants) {
    if (k.name == name) k.value = value;
  }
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
  SetConstant(&c, "lambda_max_LLt", 0.5 * c.constant("lambda_max_LLt"));
  s = certify::CheckCertificate(c);
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "P0", "lambda_max_LLt")) << s.FullReport();
}

// c with a computed, holding rate from ‖e(0)‖ = e0 as the prover would state it; and the same
// with the step count changed by dn (t_cert = N T kept consistent).
void StateRate(lyapunov::Certificate* c, double e0) {
  c->rate.computed = c->rate.holds = true;
  c->rate.from_error_m = e0;
  c->rate.steps = lyapunov::CertifiedSteps(c->filter, e0, c->rate.target_m);
  c->rate.t_cert_s = static_cast<double>(c->rate.steps) * c->filter.sample_time_s;
}
lyapunov::Certificate WithSteps(lyapunov::Certificate c, long long dn) {
  c.rate.steps += dn;
  c.rate.t_cert_s = static_cast<double>(c.rate.steps) * c.filter.sample_time_s;
  return c;
}

// The certified rate, re-derived from the confirmed λ bounds in MPFI: the prover's N passes; one
// step fewer than the worst case needs, or a t_cert that is not N T, fails (obligation "rate").
TEST(CertifyCheck, TheCertifiedRateIsRederived) {
  lyapunov::Certificate c = Small();
  StateRate(&c, 1.5);
  certify::CheckSummary s = certify::CheckCertificate(c);
  EXPECT_TRUE(s.passed) << s.FullReport();
  // The worst case y(k) = √λ_max e0 (1 − α)^(k/2) needs N − 1 or N − 2 steps (the prover adds
  // one for rounding): N − 3 is short.
  s = certify::CheckCertificate(WithSteps(c, -3));
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "rate")) << s.FullReport();
  lyapunov::Certificate wrong_t = c;
  wrong_t.rate.t_cert_s *= 0.5;
  s = certify::CheckCertificate(wrong_t);
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "rate")) << s.FullReport();
}

// A certificate whose filter has a decrease cap (SmallProblem at α = 0.5, which fails without
// one): the re-check proves (P2)/(P3) with the y − δ term in its own form and re-derives the
// capped rate in MPFI. A planted δ ten times the filter's (a faster claimed decrease) fails (P2);
// a step count short of the capped worst case fails the rate.
TEST(CertifyCheck, TheDecreaseCapIsRederivedInP2AndTheRate) {
  auto p = certify::testing::SmallProblem(0.5);
  p.filter.decrease_step = 1e-4;
  lyapunov::Certificate c = lyapunov::CertificateFromJson(nlohmann::json::parse(
      lyapunov::ToJson(certify::Certify(p, certify::testing::SmallOptions())).dump()));
  ASSERT_TRUE(c.holds);
  ASSERT_EQ(c.filter.decrease_step, 1e-4);
  StateRate(&c, 1.5);
  certify::CheckSummary s = certify::CheckCertificate(c);
  EXPECT_TRUE(s.passed) << s.FullReport();
  lyapunov::Certificate planted = c;
  planted.filter.decrease_step *= 10.0;
  s = certify::CheckCertificate(planted);
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "P2")) << s.FullReport();
  // The capped worst case: y ← max(√(1 − α) y, y − δ) needs at least N − 3 steps (the prover's
  // N is within 3 of it, lyapunov CertifiedRate tests); N − 4 % of N is short.
  s = certify::CheckCertificate(WithSteps(c, -std::max<long long>(4, c.rate.steps / 25)));
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "rate")) << s.FullReport();
}

// A holding certificate with every number derived from H scaled by k, as a prover with a wrong
// H formula would write it (the filter's H and c too, so that the filter still "covers" it).
lyapunov::Certificate WithRemainderScaled(double k) {
  lyapunov::Certificate c = Small();
  c.filter.H_m *= k;
  c.filter.c *= k;
  for (const char* name : {"H_rig_m", "c_rig", "H_filter_m", "c_filter"}) {
    SetConstant(&c, name, k * c.constant(name));
  }
  return c;
}

TEST(CertifyCheck, PlantedH_BelowTheArmsCurvatureFails) {
  // The prover does not take the filter's H on trust: certified with H/20 in the filter, (P3)
  // fails, since its own H_rig enters D(y). So the planted error is a certificate whose H, c_rig
  // and filter constants are all 1/20 of the true ones, as a wrong H formula in the prover would
  // write it: (P2) and (P3) hold with them, and a re-check replaying that formula would pass it.
  auto p = certify::testing::SmallProblem();
  p.filter.H_m /= 20.0;
  p.filter.c /= 20.0;
  const lyapunov::Certificate refused = certify::Certify(p, certify::testing::SmallOptions());
  EXPECT_FALSE(refused.holds);
  EXPECT_EQ(refused.first_failure.obligation, "P3");

  const certify::CheckSummary good = certify::CheckCertificate(Small());
  ASSERT_TRUE(good.passed) << good.FullReport();
  EXPECT_LE(good.curvature_bound_m, Small().constant("H_rig_m"));
  EXPECT_GT(good.curvature_witness_m, Small().constant("H_rig_m") / 20.0);

  const lyapunov::Certificate planted = WithRemainderScaled(1.0 / 20.0);
  const certify::CheckSummary s = certify::CheckCertificate(planted);
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "P0", "H_rig_m")) << s.FullReport();
  EXPECT_TRUE(HasCheckFailure(s, "P0", "filter_covers_remainder")) << s.FullReport();
  EXPECT_TRUE(HasCheckFailure(s, "P3")) << s.FullReport();  // no remainder bound to prove it with
  EXPECT_FALSE(HasCheckFailure(s, "P1")) << s.FullReport();
  EXPECT_FALSE(HasCheckFailure(s, "P2")) << s.FullReport();
  ASSERT_FALSE(s.failures.empty());
  EXPECT_NE(s.failures[0].message.find("automatic differentiation"), std::string::npos);
  // It checks bounds, not the prover's formula: at 1/2 (2.43 m) H is still above the arm's
  // curvature over this box, and the certificate still proves what it states.
  const certify::CheckSummary half = certify::CheckCertificate(WithRemainderScaled(0.5));
  EXPECT_TRUE(half.passed) << half.FullReport();
}

TEST(CertifyCheck, PlantedJacobianErrorFailsP1) {
  // The prover's Jacobian is that of another arm (joint 3's offset moved by 1.1 rad): over
  // q3 ∈ [−0.1, 1.3] it proves σ_min ≥ s, also near the true UR10's elbow singularity at q3 = 0.
  auto p = certify::testing::SmallProblem();
  p.q_min_rad[2] = -0.1;
  p.q_max_rad[2] = 1.3;
  const ur::UrModel arm = p.model;
  p.model.dh[2].theta_offset_rad += 1.1;
  lyapunov::Certificate c = certify::Certify(p, certify::testing::SmallOptions());
  ASSERT_TRUE(c.holds);
  c.model = arm;  // the certificate states the true arm
  const certify::CheckSummary s = certify::CheckCertificate(c);
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "P1")) << s.FullReport();
  EXPECT_FALSE(HasCheckFailure(s, "P0")) << s.FullReport();
  EXPECT_FALSE(HasCheckFailure(s, "P2")) << s.FullReport();
  // The failing leaves are those near the elbow; the others pass.
  EXPECT_LT(s.failures_total, c.joint_counts.proved);
}

TEST(CertifyCheck, PlantedDecreaseErrorFailsP3) {
  // The filter's c edited after the proof to a quarter, with the excess the prover would record
  // for it: every constant is a valid bound and (P2) holds (a smaller c only helps it), but
  // D(y) = β + (c_true − c_f)U_box² ≥ y, so the true V need not decrease.
  lyapunov::Certificate c = Small();
  c.filter.c *= 0.25;
  SetConstant(&c, "c_filter", c.filter.c);
  SetConstant(&c, "c_excess", std::nextafter(c.constant("c_rig") - c.filter.c, 1.0));
  c.filter_covers_remainder = false;
  c.invariant_ball_proved = false;
  const certify::CheckSummary s = certify::CheckCertificate(c);
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "P3")) << s.FullReport();
  EXPECT_FALSE(HasCheckFailure(s, "P0")) << s.FullReport();
  EXPECT_FALSE(HasCheckFailure(s, "P1")) << s.FullReport();
  EXPECT_FALSE(HasCheckFailure(s, "P2")) << s.FullReport();
  ASSERT_FALSE(s.failures.empty());
  EXPECT_FALSE(s.failures[0].path.empty());  // a leaf, named by its path
}

// Behind the URScript wire (the ideal actuator at 10 rad/s², as certify_test's
// TheActuatorMarginIsCheckedInP0): the re-check derives the actuator margin's need itself, with
// its own ‖J_pos‖ bound from first-order jets, and passes what certify made; the margin cut to
// Behind a predicted latency (ur-e-series, d = 1) the re-check passes the certificate, and one
// whose latency is raised to 8 after the fact (the margin made for 1) fails P0; so does one with
// a latency outside 0..15. (At d = 2 the re-check still passes: its J̄ over the region's reach,
// 1.39, is well below the global bound the filter's margin was made with.)
TEST(CertifyCheck, ThePredictedLatencyIsRederived) {
  auto p = certify::testing::LatentActuatorProblem();
  const lyapunov::Certificate c = lyapunov::CertificateFromJson(nlohmann::json::parse(
      lyapunov::ToJson(certify::Certify(p, certify::testing::SmallOptions())).dump()));
  ASSERT_TRUE(c.holds) << c.statement;
  ASSERT_EQ(c.filter.latency_periods, 1);
  const certify::CheckSummary s = certify::CheckCertificate(c);
  EXPECT_TRUE(s.passed) << s.FullReport();
  lyapunov::Certificate later = c;
  later.filter.latency_periods = 8;
  const certify::CheckSummary t = certify::CheckCertificate(later);
  EXPECT_FALSE(t.passed);
  EXPECT_TRUE(HasCheckFailure(t, "P0", "margin_actuator")) << t.FullReport();
  lyapunov::Certificate wild = c;
  wild.filter.latency_periods = 16;
  EXPECT_TRUE(HasCheckFailure(certify::CheckCertificate(wild), "P0", "filter.latency_periods"));
}

// 40 % of what the prover required fails the re-check in P0, naming it.
TEST(CertifyCheck, TheActuatorMarginIsRederived) {
  auto p = certify::testing::IdealActuatorProblem();
  const lyapunov::Certificate c = lyapunov::CertificateFromJson(nlohmann::json::parse(
      lyapunov::ToJson(certify::Certify(p, certify::testing::SmallOptions())).dump()));
  ASSERT_TRUE(c.holds) << c.statement;
  const certify::CheckSummary s = certify::CheckCertificate(c);
  EXPECT_TRUE(s.passed) << s.FullReport();
  EXPECT_GT(s.jacobian_boxes, 0);
  // The re-check's J̄ is a bound of ‖J_pos‖_F over the region's reach: at most the prover's
  // global one, and above the UR10's reach-free lower bound at q = 0 (‖J‖_F ≥ its largest column).
  EXPECT_LE(s.jacobian_bound, c.constant("jacobian_bound_rig"));
  EXPECT_GT(s.jacobian_bound, 0.5);
  lyapunov::Certificate cut = c;
  cut.filter.margin_actuator = 0.4 * c.constant("margin_actuator_required");
  const certify::CheckSummary t = certify::CheckCertificate(cut);
  EXPECT_FALSE(t.passed);
  EXPECT_TRUE(HasCheckFailure(t, "P0", "margin_actuator")) << t.FullReport();
  // The modelled ramp, in the re-check's own form (m − ρ, m = aT − √(aT (aT − 2ρ))): a speed
  // margin 1 % short fails, and so does a qd_min above the limits less it.
  lyapunov::Certificate slow = c;
  slow.filter.speed_margin_rad_s *= 0.99;
  const certify::CheckSummary u = certify::CheckCertificate(slow);
  EXPECT_FALSE(u.passed);
  EXPECT_TRUE(HasCheckFailure(u, "P0", "filter.speed_margin_rad_s")) << u.FullReport();
  lyapunov::Certificate high = c;
  SetConstant(&high, "qd_min_rad_s", c.model.qd_max_rad_s.minCoeff());
  const certify::CheckSummary h = certify::CheckCertificate(high);
  EXPECT_FALSE(h.passed);
  EXPECT_TRUE(HasCheckFailure(h, "P0", "qd_min_rad_s")) << h.FullReport();
}

TEST(CertifyCheck, ACertificateThatDoesNotHoldFails) {
  const lyapunov::Certificate c = certify::Certify(certify::testing::SmallProblem(1e-4, false),
                                                   certify::testing::SmallOptions());
  const certify::CheckSummary s = certify::CheckCertificate(c);
  EXPECT_FALSE(s.passed);
  EXPECT_TRUE(HasCheckFailure(s, "claim"));
}

}  // namespace
