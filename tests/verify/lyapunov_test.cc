// Bound-checking suite, part 1: the exact Lyapunov difference (eq. 16, eq. 17, eq. 18), the
// algebra of the inequality chain (eq. 25) -> (eq. 26) = (eq. 21), and the appendix expansion
// (eq. 24) on a linear plant.
#include "verify/lyapunov.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "controller/critic_law.h"
#include "controller/network.h"
#include "controller/registry.h"
#include "scenarios/scenario.h"
#include "ur/kinematics.h"
#include "verify/constants.h"
#include "verify/sampling.h"
#include "verify_test_util.h"

namespace lyapac::verify {
namespace {

using testing::Paper;
using testing::QuickConstants;

// Independent path: drive the scenario's controller directly, compute e(k+1) by our own forward
// kinematics, and evaluate (eq. 16) at k and k+1 as whole sums; compare with the library's ΔL_c,
// which it assembles from differences of like terms.
void CheckAgainstDirectEvaluation(const std::string& name, lyapunov::CostToGo ctg) {
  const scenarios::Scenario sc = Paper(name);
  const lyapunov::DesignConstants c = QuickConstants(sc);
  LyapunovOptions lo;
  lo.cost_to_go = ctg;
  lo.horizon_steps = 7;
  LyapunovEvaluator ev(sc, c, lo);
  SamplingOptions so;
  ur::Ur10Data data(sc.model);
  const auto ref = controller::MakeTrajectory(sc.reference);
  const double T = sc.common.sample_time_s;
  for (int i = 0; i < 40; ++i) {
    VerifyState st;
    DrawState(StateSpaceOf(sc, "ac"), so, i % 2 ? SamplerKind::kHalton : SamplerKind::kUniform, i,
              &st);
    LyapunovResult r;
    ev.Evaluate(st, &r);
    ASSERT_TRUE(r.ok);

    auto ctl = controller::MakeController(sc, "ac");
    controller::KinematicController* ac = ctl.get();
    ac->SetWeights(st.actor, st.critic);
    ur::ComputeForwardKinematics(sc.model, st.q, &data);
    const Vector3d xd0 = data.p_BE + st.e;
    const Vector3d r0 = ref->Position(st.t_ref_s);
    auto xd = [&](int k) -> Vector3d { return xd0 + ref->Position(st.t_ref_s + k * T) - r0; };
    std::vector<controller::StepOutput> outs(lo.horizon_steps + 1);
    Vector6d q = st.q;
    for (int k = 0; k <= lo.horizon_steps; ++k) {
      ASSERT_EQ(ac->Step(k, q, xd(k), xd(k + 1), &outs[k]), controller::StepStatus::kOk);
      q += T * outs[k].u;
    }
    // e(k+1) from our own FK at q(k+1) = q(k) + T u(k).
    ur::ComputeForwardKinematics(sc.model, st.q + T * outs[0].u, &data);
    const Vector3d e1 = xd(1) - data.p_BE;
    double Jk = 0, Jk1 = 0;
    if (ctg == lyapunov::CostToGo::kRollout) {
      for (int k = 0; k < lo.horizon_steps; ++k) Jk += outs[k].psi;
      for (int k = 1; k <= lo.horizon_steps; ++k) Jk1 += outs[k].psi;
    } else if (ctg == lyapunov::CostToGo::kBellman) {
      Jk = outs[0].psi;
    } else {
      Jk1 = 0.5 * (outs[0].lambda_hat + outs[1].lambda_hat).dot(T * outs[0].u);
    }
    const double L0 =
        outs[0].e.squaredNorm() + 2 * c.gamma * Jk + 0.5 * c.xi * outs[0].e_c.squaredNorm();
    const double L1 = e1.squaredNorm() + 2 * c.gamma * Jk1 + 0.5 * c.xi * outs[1].e_c.squaredNorm();
    // Rounding: L is a sum of terms ≤ |L|; each sum and the difference lose a few eps·|L|.
    const double tol = 1e-12 * std::max(1.0, std::abs(L0) + std::abs(L1));
    EXPECT_NEAR(r.dL, L1 - L0, tol) << name << " sample " << i;
    EXPECT_NEAR(r.L_k, L0, tol);
    EXPECT_NEAR(r.L_k1, L1, tol);
    EXPECT_NEAR(r.dL, r.L_k1 - r.L_k, tol);
  }
}

TEST(LyapunovDifference, EqualsDirectEvaluationOf16RolloutCostToGo) {
  CheckAgainstDirectEvaluation("paper-sim", lyapunov::CostToGo::kRollout);
  CheckAgainstDirectEvaluation("paper-experiment", lyapunov::CostToGo::kRollout);
}

TEST(LyapunovDifference, EqualsDirectEvaluationOf16BellmanAndCriticCostToGo) {
  CheckAgainstDirectEvaluation("paper-sim", lyapunov::CostToGo::kBellman);
  CheckAgainstDirectEvaluation("paper-sim", lyapunov::CostToGo::kCritic);
}

TEST(LyapunovDifference, IsDeterministic) {
  const scenarios::Scenario sc = Paper("paper-sim");
  const lyapunov::DesignConstants c = QuickConstants(sc);
  LyapunovEvaluator a(sc, c, {}), b(sc, c, {});
  VerifyState st;
  DrawState(StateSpaceOf(sc, "ac"), {}, SamplerKind::kUniform, 12345, &st);
  LyapunovResult ra, rb, ra2;
  a.Evaluate(st, &ra);
  b.Evaluate(st, &rb);
  a.Evaluate(st, &ra2);
  EXPECT_EQ(ra.dL, rb.dL);
  EXPECT_EQ(ra.dL, ra2.dL);
  EXPECT_EQ(ra.bound21, rb.bound21);
}

TEST(LyapunovDifference, StateFileRoundTripsExactly) {
  const scenarios::Scenario sc = Paper("paper-experiment");
  VerifyState st;
  DrawState(StateSpaceOf(sc, "ac"), {}, SamplerKind::kHalton, 7, &st);
  const VerifyState back = VerifyStateFromJson(nlohmann::json::parse(ToJson(st).dump()));
  EXPECT_EQ(back.q, st.q);
  EXPECT_EQ(back.e, st.e);
  EXPECT_EQ(back.t_ref_s, st.t_ref_s);
  EXPECT_EQ(back.critic.W_in, st.critic.W_in);
  EXPECT_EQ(back.actor.W_out, st.actor.W_out);
  EXPECT_THROW(VerifyStateFromJson(nlohmann::json::object()), std::invalid_argument);
}

// (eq. 26) upper-bounds (eq. 25) whenever Assumptions 1-2 hold: ‖J‖ ≤ λ_J, ideal co-state
// W_cᵀσ + ε_c with ‖W_c‖₂ ≤ φ_cM, ‖σ‖ ≤ σ_M, ‖ε_c‖ ≤ ε_cM. Pure algebra: any failure is a lyapac
// bug.
TEST(InequalityChain, Bound26UpperBounds25UnderAssumptions) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> U(-1.0, 1.0), P(0.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    lyapunov::DesignConstants c;
    c.sample_time_s = std::pow(10.0, -3.0 + 2.5 * P(rng));  // 1 ms .. 0.3 s: T large stresses D
    const int h = 1 + static_cast<int>(P(rng) * 15);
    Matrix3d A = Matrix3d::Random();
    const Matrix3d Q = A * A.transpose() + 0.1 * Matrix3d::Identity();
    Matrix6d B = Matrix6d::Random();
    const Matrix6d R = B * B.transpose() + 0.1 * Matrix6d::Identity();
    const Matrix6d R_inv = R.inverse();
    Matrix36d J = Matrix36d::Random() * 2.0 * P(rng);
    c.lambda_J = lyapunov::SpectralNorm36(J) * (1.0 + P(rng));
    Eigen::JacobiSVD<Matrix3d> sq(Q);
    Eigen::JacobiSVD<Matrix6d> sr(R), sri(R_inv);
    c.norm_Q = sq.singularValues()(0);
    c.norm_R = sr.singularValues()(0);
    c.norm_R_inv = sri.singularValues()(0);
    c.K_J = c.sample_time_s * c.sample_time_s * c.lambda_J * c.norm_R_inv;
    c.sigma_M = std::sqrt(static_cast<double>(h));
    c.phi_cM = 3.0 * P(rng);
    c.eps_cM = 3.0 * P(rng);
    c.gamma = 5.0 * P(rng);
    Eigen::MatrixXd W = Eigen::MatrixXd::Random(h, 6);
    W *= c.phi_cM * P(rng) /
         std::max(1e-300, Eigen::JacobiSVD<Eigen::MatrixXd>(W).singularValues()(0));
    Eigen::VectorXd sigma(h);
    for (int i = 0; i < h; ++i) sigma[i] = 1.0 / (1.0 + std::exp(-5.0 * U(rng)));
    Vector6d eps = Vector6d::Random();
    eps *= c.eps_cM * P(rng) / std::max(1e-300, eps.norm());
    const Vector6d ideal = W.transpose() * sigma + eps;
    const double e = 2.0 * P(rng), ue = 5.0 * P(rng);
    const double J_norm = lyapunov::SpectralNorm36(J);
    const double D_norm = lyapunov::SpectralNorm36(c.sample_time_s * c.sample_time_s * J * R_inv);
    const double b25 =
        lyapunov::Bound25(J, R_inv, Q, c.sample_time_s, ideal, e, ue, c.gamma, c.norm_Q, c.norm_R);
    const double b26 = lyapunov::Bound21(c, e, ue, J_norm, D_norm);
    const double scale =
        std::abs(b25) + std::abs(b26) +
        2 * e * e * (1 + c.norm_Q * c.norm_Q * D_norm * D_norm * J_norm * J_norm) +
        4 * D_norm * D_norm * (c.phi_cM * c.phi_cM * c.sigma_M * c.sigma_M + c.eps_cM * c.eps_cM);
    ASSERT_LE(b25, b26 + 1e-12 * scale) << "trial " << trial;
    // And with the constants instead of the state's ‖J‖, ‖D‖ (Assumption 1 and K_J ≥ ‖D‖).
    ASSERT_LE(b26, lyapunov::Bound21(c, e, ue, c.lambda_J, c.K_J) + 1e-12 * scale);
    ++checked;
  }
  EXPECT_EQ(checked, 20000);
}

TEST(UubRadii, BoundVanishesOnTheRadii) {
  lyapunov::DesignConstants c;
  c.norm_Q = 10;
  c.norm_R = 0.1;
  c.lambda_J = 1.5;
  c.K_J = 0.01;
  c.sigma_M = std::sqrt(6.0);
  c.phi_cM = 2;
  c.eps_cM = 3;
  c.gamma_min = lyapunov::GammaMin(c.norm_Q, c.K_J, c.lambda_J);
  c.gamma = 2 * c.gamma_min;
  lyapunov::ComputeUubRadii(&c);
  // (eq. 22) is where (eq. 21), with ‖J‖ = λ_J and ‖D‖ = K_J, crosses zero along each axis.
  EXPECT_NEAR(lyapunov::Bound21(c, c.r_e, 0.0, c.lambda_J, c.K_J), 0.0, 1e-14);
  EXPECT_NEAR(lyapunov::Bound21(c, 0.0, c.r_ue, c.lambda_J, c.K_J), 0.0, 1e-14);
  EXPECT_LT(lyapunov::Bound21(c, 1.01 * c.r_e, 0.0, c.lambda_J, c.K_J), 0.0);
  c.gamma = 0.5 * c.gamma_min;
  lyapunov::ComputeUubRadii(&c);
  EXPECT_TRUE(std::isinf(c.r_e));
}

// ---- Linear plant (constant J, x = x0 + J q: the Euler model (eq. 1) is exact) with the
// linearised critic (output layer only: λ̂ is linear in W_co, so the weight step realises Δe_c
// exactly) and the actor replaced by u = u* = u_d − T R⁻¹ λ̂(k+1) (the assumption behind eq. 14).
struct LinearPlantStep {
  double exact_dL, expansion24, e_sq, g_sq, dropped_dec_sq, state_change_term, trace_residual,
      trace_scale;
};

Vector6d OptimalU(const controller::Network& critic, const Matrix36d& J, const Matrix6d& R_inv,
                  double T, const Vector3d& e, const Vector3d& G, Vector3d* e_next) {
  // u = −T R⁻¹ λ̂(e + G − T J u) (u_d = 0): a contraction for small T; iterate to convergence.
  Vector6d u = Vector6d::Zero();
  controller::NetworkEval ev;
  for (int it = 0; it < 200; ++it) {
    *e_next = e + G - T * J * u;
    controller::Evaluate(critic, *e_next, &ev);
    const Vector6d un = -T * R_inv * ev.out;
    if ((un - u).norm() <= 1e-16 * (1.0 + u.norm())) {
      u = un;
      break;
    }
    u = un;
  }
  *e_next = e + G - T * J * u;
  return u;
}

LinearPlantStep LinearPlant(double T, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Matrix36d J;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 6; ++j) J(i, j) = U(rng);
  const Matrix3d Q = 10.0 * Matrix3d::Identity();
  const Matrix6d R = 0.1 * Matrix6d::Identity(), R_inv = R.inverse();
  const double xi = 10.0, gamma = 0.5;
  controller::Network critic;
  critic.Initialize(6, -1.0, 1.0, &rng);
  const Vector3d e(0.3, -0.2, 0.1);
  const Vector3d v(0.06, -0.05, 0.04);  // reference velocity [m/s]: G = v T
  const Vector3d G = v * T;             // u_d = 0 → G_d = 0, g = G
  controller::NetworkEval ev0, ev1;
  Vector3d e1;
  const Vector6d u0 = OptimalU(critic, J, R_inv, T, e, G, &e1);
  controller::Evaluate(critic, e, &ev0);
  controller::Evaluate(critic, e1, &ev1);
  const Vector6d ec0 = ev0.out - (-J.transpose() * Q * e + ev1.out);
  controller::CriticTolerances tol;
  std::uint32_t flags = 0;
  const Vector6d dec = controller::LyapunovCriticErrorChange(xi, G, e1, ec0, tol, &flags);
  controller::CriticStep step;
  step.Reset(6);
  controller::RealizeOutputLayer(ev0.s, dec, tol, &step);
  controller::Network critic1 = critic;
  critic1.W_out += step.dW_out;
  controller::NetworkEval ev0n;
  controller::Evaluate(critic1, e, &ev0n);
  const Vector6d dec_real = ev0n.out - ev0.out;
  // Step k+1 with the updated critic.
  Vector3d e2;
  OptimalU(critic1, J, R_inv, T, e1, G, &e2);
  controller::NetworkEval ev1n, ev2n;
  controller::Evaluate(critic1, e1, &ev1n);
  controller::Evaluate(critic1, e2, &ev2n);
  const Vector6d ec1 = ev1n.out - (-J.transpose() * Q * e1 + ev2n.out);
  const double psi = 0.5 * (e.dot(Q * e) + u0.dot(R * u0));  // u_e = u_d − u = −u
  LinearPlantStep s;
  s.exact_dL = e1.squaredNorm() - e.squaredNorm() +
               0.5 * xi * (ec1.squaredNorm() - ec0.squaredNorm()) - 2 * gamma * psi;
  s.expansion24 = lyapunov::Expansion24(J, R_inv, Q, T, e, ev1.out - J.transpose() * Q * e, xi, ec0,
                                        dec_real, e1, G, gamma, psi);
  s.e_sq = e.squaredNorm();
  s.g_sq = G.squaredNorm();
  const Vector6d delta = ec1 - ec0 - dec_real;
  s.dropped_dec_sq = 0.5 * xi * dec_real.squaredNorm();
  s.state_change_term =
      xi * ec0.dot(delta) + 0.5 * xi * (delta.squaredNorm() + 2 * dec_real.dot(delta));
  s.trace_residual = xi * ec0.dot(dec_real) + 2 * G.dot(e1);
  s.trace_scale = std::abs(2 * G.dot(e1));
  return s;
}

TEST(AppendixExpansion, TraceConditionHoldsOnLinearPlant) {
  for (double T : {0.008, 0.002, 0.0005}) {
    const LinearPlantStep s = LinearPlant(T, 3);
    ASSERT_GT(s.trace_scale, 0.0);
    // Output-layer realisation is linear in W_co, so (eq. 27) holds up to rounding of O(1) terms.
    EXPECT_LE(std::abs(s.trace_residual), 1e-12 * std::max(1.0, s.trace_scale)) << "T = " << T;
  }
}

TEST(AppendixExpansion, MatchesExactDifferenceUpToTheDroppedTerms) {
  // Exact ΔL_c − (eq. 24) = −‖e(k)‖² (dropped from (eq. 18) to (eq. 23)) − ‖G − G_d‖²
  // ((eq. 24) counts the cross term twice) + ½Ξ‖Δe_c‖² (dropped, "Δe_c small") + the change of e_c
  // that the state change e(k) → e(k+1) causes (ignored by (eq. 24)). The identity is exact; check
  // it to rounding.
  for (double T : {0.008, 0.002, 0.0005}) {
    const LinearPlantStep s = LinearPlant(T, 5);
    const double predicted =
        s.expansion24 - s.e_sq - s.g_sq + s.dropped_dec_sq + s.state_change_term;
    EXPECT_NEAR(s.exact_dL, predicted, 1e-11 * (1.0 + std::abs(s.expansion24))) << "T = " << T;
  }
}

TEST(AppendixExpansion, DroppedTermsScaleAsExpectedWithT) {
  // Halving T: ‖G − G_d‖² and ½Ξ‖Δe_c‖² are second order (ratio → 4); the state-change term of
  // e_c is first order (ratio → 2), so (eq. 24) misses a term of order T, not T².
  // T small enough for the asymptotic regime (at 2 ms vs 1 ms the O(T²) part of the state
  // change still shifts the ratio to ≈ 1.76).
  const LinearPlantStep a = LinearPlant(2e-4, 11), b = LinearPlant(1e-4, 11);
  EXPECT_NEAR(a.g_sq / b.g_sq, 4.0, 1e-9);
  EXPECT_NEAR(a.dropped_dec_sq / b.dropped_dec_sq, 4.0, 0.2);
  EXPECT_NEAR(a.state_change_term / b.state_change_term, 2.0, 0.2);
}

}  // namespace
}  // namespace lyapac::verify
