// Structured critic laws against the dense appendix forms (critic_law_literal.h), Lemma 1, the
// trace condition the law was derived from, and the degenerate-case rules.
#include "controller/critic_law.h"

#include <gtest/gtest.h>

#include <random>

#include "controller/critic_law_literal.h"
#include "tests/util/eigen_compare.h"

namespace lyapac::controller {
namespace {

using literal::KronMethod;
using literal::PinvMethod;
using lyapac::testing::RelativeError;

struct Case {
  Network critic;
  NetworkEval eval;
  Vector3d e;
  Vector6d delta_ec;
};

Case RandomCase(int h, std::mt19937_64* rng, Activation act = Activation::kSigmoid) {
  Case c;
  c.critic.activation = act;
  c.critic.Initialize(h, -1.0, 1.0, rng);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int i = 0; i < 3; ++i) c.e[i] = u(*rng);
  for (int i = 0; i < 6; ++i) c.delta_ec[i] = u(*rng);
  Evaluate(c.critic, c.e, &c.eval);
  return c;
}

Eigen::VectorXd Vec(const Eigen::MatrixXd& m) {
  return Eigen::Map<const Eigen::VectorXd>(m.data(), m.size());
}

class CriticLawSizes : public ::testing::TestWithParam<int> {};

TEST(CriticLaw, Lemma1HoldsNumerically) {
  // f = Aᵀ B = (I_m ⊗ Bᵀ) vec(A) (eq. 30), for both Kronecker implementations.
  std::mt19937_64 rng(3);
  for (int h : {1, 3, 6, 15}) {
    const Eigen::MatrixXd A = Eigen::MatrixXd::Random(h, 6);
    const Eigen::VectorXd B = Eigen::VectorXd::Random(h);
    const Eigen::VectorXd f = A.transpose() * B;
    for (auto m : {KronMethod::kExplicit, KronMethod::kEigenUnsupported}) {
      EXPECT_LT(RelativeError(literal::Lemma1Rhs(A, B, m), f), 1e-14) << "h=" << h;
    }
  }
}

TEST(CriticLaw, DenseGradientsMatchDirectionalDerivatives) {
  // ∇_o, ∇_i against central differences of λ̂ along random weight directions:
  // error ≈ h²|∂³λ̂| + ε/h; with h = 1e-5 both are ≲ 1e-10, tolerance 1e-8.
  std::mt19937_64 rng(5);
  for (int h : {1, 6, 15}) {
    Case c = RandomCase(h, &rng);
    const Eigen::MatrixXd go = literal::OutputGradient(c.eval.s, KronMethod::kExplicit);
    const Eigen::MatrixXd gi = literal::InputGradient(c.critic, c.eval, c.e, KronMethod::kExplicit);
    const double step = 1e-5;
    Network p = c.critic, m = c.critic;
    const OutputWeights dWo = OutputWeights::Random(h, 6);
    const InputWeights dWi = InputWeights::Random(3, h);
    p.W_out += step * dWo;
    m.W_out -= step * dWo;
    NetworkEval ep, em;
    Evaluate(p, c.e, &ep);
    Evaluate(m, c.e, &em);
    EXPECT_LT(((ep.out - em.out) / (2 * step) - go * Vec(dWo)).norm(), 1e-8);
    p = c.critic;
    m = c.critic;
    p.W_in += step * dWi;
    m.W_in -= step * dWi;
    Evaluate(p, c.e, &ep);
    Evaluate(m, c.e, &em);
    EXPECT_LT(((ep.out - em.out) / (2 * step) - gi * Vec(dWi)).norm(), 1e-8);
  }
}

TEST_P(CriticLawSizes, StructuredEqualsLiteral) {
  const int h = GetParam();
  std::mt19937_64 rng(100 + h);
  const CriticTolerances tol;
  for (int trial = 0; trial < 20; ++trial) {
    Case c = RandomCase(h, &rng);
    JointsByHidden M;
    ComputeCriticM(c.critic, c.eval, &M);
    const Eigen::MatrixXd go = literal::OutputGradient(c.eval.s, KronMethod::kEigenUnsupported);
    const Eigen::MatrixXd gi =
        literal::InputGradient(c.critic, c.eval, c.e, KronMethod::kEigenUnsupported);
    Eigen::MatrixXd g(6, go.cols() + gi.cols());
    g << go, gi;
    for (auto pinv : {PinvMethod::kCompleteOrthogonal, PinvMethod::kSvd}) {
      // Output layer: σ Δe_cᵀ/‖σ‖² = ∇_o⁺ Δe_c = 2 𝔖_o⁺ ∇_oᵀ Δe_c.
      CriticStep s;
      s.Reset(h);
      RealizeOutputLayer(c.eval.s, c.delta_ec, tol, &s);
      EXPECT_LT(RelativeError(Vec(s.dW_out), literal::MinNormStep(go, c.delta_ec, pinv)), 1e-10);
      EXPECT_LT(RelativeError(Vec(s.dW_out), literal::SFormStep(go, c.delta_ec, 2.0, pinv)), 1e-10);
      // Input layer: e (M⁺Δe_c)ᵀ/‖e‖² = ∇_i⁺ Δe_c.
      s.Reset(h);
      RealizeInputLayer(c.e, M, c.delta_ec, tol, &s);
      EXPECT_LT(RelativeError(Vec(s.dW_in), literal::MinNormStep(gi, c.delta_ec, pinv)), 1e-10)
          << "h=" << h;
      // Joint: minimum-norm over [∇_o ∇_i].
      s.Reset(h);
      RealizeJoint(c.eval.s, c.e, M, c.delta_ec, tol, &s);
      OutputWeights dWo;
      InputWeights dWi;
      literal::UnstackJointStep(literal::MinNormStep(g, c.delta_ec, pinv), h, &dWo, &dWi);
      Eigen::VectorXd structured(g.cols()), dense(g.cols());
      structured << Vec(s.dW_out), Vec(s.dW_in);
      dense << Vec(dWo), Vec(dWi);
      EXPECT_LT(RelativeError(structured, dense), 1e-10) << "h=" << h;
    }
  }
}

TEST_P(CriticLawSizes, PrintedScalingIsAQuarterOfTheConsistentStep) {
  // (eq. 37) as printed, −𝔖⁺∇ᵀΞ⁻¹ a e_c/‖e_c‖² with 𝔖 = 2∇ᵀ∇, is ¼ ∇⁺Δe_c.
  const int h = GetParam();
  std::mt19937_64 rng(200 + h);
  Case c = RandomCase(h, &rng);
  CriticLawOptions opt;
  opt.realization = LyapunovRealization::kOutputOnly;
  opt.scaling = LyapunovScaling::kPrinted;
  CriticUpdateInputs in;
  in.critic = &c.critic;
  in.eval_k = &c.eval;
  in.e = c.e;
  in.e_next = Vector3d(0.1, -0.2, 0.3);
  in.G_minus_Gd = Vector3d(0.01, 0.02, -0.005);
  in.e_c = Vector6d::Random();
  JointsByHidden M;
  CriticStep s;
  ComputeCriticStep(opt, in, &M, &s);
  const double a = in.G_minus_Gd.dot(in.e_next);
  const Eigen::MatrixXd go = literal::OutputGradient(c.eval.s, KronMethod::kExplicit);
  const Eigen::MatrixXd Sform = 2.0 * go.transpose() * go;
  const Eigen::VectorXd printed = -literal::PseudoInverse(Sform, PinvMethod::kCompleteOrthogonal) *
                                  go.transpose() * (a / opt.xi) * in.e_c / in.e_c.squaredNorm();
  EXPECT_LT(RelativeError(Vec(s.dW_out), printed), 1e-10);
}

TEST_P(CriticLawSizes, LinearisedStepSatisfiesTheTraceCondition) {
  // After the step, the linearised change of λ̂, ∇ Δvec(W), is Δe_c, and
  // Ξ e_cᵀ Δe_c = −2 (G − G_d)ᵀ e(k+1) (the scalar trace term of (eq. 24) set to zero).
  const int h = GetParam();
  std::mt19937_64 rng(300 + h);
  for (auto realization : {LyapunovRealization::kJoint, LyapunovRealization::kOutputOnly}) {
    Case c = RandomCase(h, &rng);
    CriticLawOptions opt;
    opt.realization = realization;
    CriticUpdateInputs in;
    in.critic = &c.critic;
    in.eval_k = &c.eval;
    in.e = c.e;
    in.e_next = Vector3d::Random();
    in.G_minus_Gd = Vector3d::Random() * 0.01;
    in.e_c = Vector6d::Random();
    JointsByHidden M;
    CriticStep s;
    ComputeCriticStep(opt, in, &M, &s);
    ASSERT_EQ(s.flags & kNoCriticStep, 0u);
    const Eigen::MatrixXd go = literal::OutputGradient(c.eval.s, KronMethod::kExplicit);
    const Eigen::MatrixXd gi = literal::InputGradient(c.critic, c.eval, c.e, KronMethod::kExplicit);
    const Vector6d realized = go * Vec(s.dW_out) + gi * Vec(s.dW_in);
    const double lhs = opt.xi * in.e_c.dot(realized);
    const double rhs = -2.0 * in.G_minus_Gd.dot(in.e_next);
    EXPECT_NEAR(lhs, rhs, 1e-9 * std::max(1.0, std::abs(rhs))) << "h=" << h;
  }
}

TEST_P(CriticLawSizes, GradientStepEqualsDenseTranspose) {
  const int h = GetParam();
  std::mt19937_64 rng(400 + h);
  Case c = RandomCase(h, &rng);
  JointsByHidden M;
  ComputeCriticM(c.critic, c.eval, &M);
  const Vector6d e_c = Vector6d::Random();
  CriticStep s;
  s.Reset(h);
  AddGradientStep(c.eval.s, c.e, M, e_c, 0.3, &s);
  const Eigen::MatrixXd go = literal::OutputGradient(c.eval.s, KronMethod::kExplicit);
  const Eigen::MatrixXd gi = literal::InputGradient(c.critic, c.eval, c.e, KronMethod::kExplicit);
  EXPECT_LT(RelativeError(Vec(s.dW_out), Eigen::VectorXd(-0.3 * go.transpose() * e_c)), 1e-12);
  EXPECT_LT(RelativeError(Vec(s.dW_in), Eigen::VectorXd(-0.3 * gi.transpose() * e_c)), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Hidden, CriticLawSizes, ::testing::Values(1, 3, 6, 15));

TEST(CriticLaw, ConsistentDeltaEcFormula) {
  // (eq. 28) consistent: Δe_c = −2 Ξ⁻¹ (G − G_d)ᵀ e(k+1) e_c / ‖e_c‖², computed by hand.
  const Vector3d g(0.1, 0.2, 0.3), en(1.0, -1.0, 2.0);
  Vector6d ec;
  ec << 1, 0, 0, 0, 0, 1;
  std::uint32_t flags = 0;
  const Vector6d d = LyapunovCriticErrorChange(10.0, g, en, ec, CriticTolerances{}, &flags);
  // (G − G_d)ᵀe(k+1) = 0.1 − 0.2 + 0.6 = 0.5; −2·0.5/(10·2) = −0.05.
  Vector6d expected;
  expected << -0.05, 0, 0, 0, 0, -0.05;
  EXPECT_LT((d - expected).norm(), 1e-15);
  EXPECT_EQ(flags, 0u);
}

TEST(CriticLaw, ZeroCriticErrorSkipsTheLyapunovStep) {
  std::mt19937_64 rng(7);
  Case c = RandomCase(6, &rng);
  CriticLawOptions opt;
  CriticUpdateInputs in;
  in.critic = &c.critic;
  in.eval_k = &c.eval;
  in.e = c.e;
  in.e_next = Vector3d::Ones();
  in.G_minus_Gd = Vector3d::Ones();
  in.e_c = Vector6d::Zero();
  JointsByHidden M;
  CriticStep s;
  ComputeCriticStep(opt, in, &M, &s);
  EXPECT_TRUE(s.flags & kSmallCriticError);
  EXPECT_TRUE(s.flags & kNoCriticStep);
  EXPECT_EQ(s.dW_out.norm() + s.dW_in.norm(), 0.0);
}

TEST(CriticLaw, ZeroGMinusGdMeansNoCriticMotion) {
  // The caveat of docs/design.md ("Caveat: with u_d = J⁺G/T the law does not act"): with u_d =
  // J⁺G/T, G − G_d = 0 and the law does not move the critic.
  std::mt19937_64 rng(8);
  Case c = RandomCase(6, &rng);
  CriticLawOptions opt;
  CriticUpdateInputs in;
  in.critic = &c.critic;
  in.eval_k = &c.eval;
  in.e = c.e;
  in.e_next = Vector3d::Ones();
  in.G_minus_Gd = Vector3d::Zero();
  in.e_c = Vector6d::Ones();
  JointsByHidden M;
  CriticStep s;
  ComputeCriticStep(opt, in, &M, &s);
  EXPECT_EQ(s.dW_out.norm() + s.dW_in.norm(), 0.0);
}

TEST(CriticLaw, TanhAtZeroInputSkipsBothLayers) {
  // tanh(0) = 0 so σ = 0 (output layer cannot move λ̂), and e = 0 (input layer cannot either).
  std::mt19937_64 rng(9);
  Network critic;
  critic.activation = Activation::kTanh;
  critic.Initialize(6, -1, 1, &rng);
  NetworkEval ev;
  const Vector3d e = Vector3d::Zero();
  Evaluate(critic, e, &ev);
  ASSERT_EQ(ev.s.norm(), 0.0);
  CriticLawOptions opt;
  CriticUpdateInputs in;
  in.critic = &critic;
  in.eval_k = &ev;
  in.e = e;
  in.e_next = Vector3d::Ones();
  in.G_minus_Gd = Vector3d::Ones();
  in.e_c = Vector6d::Ones();
  for (auto r : {LyapunovRealization::kJoint, LyapunovRealization::kOutputOnly,
                 LyapunovRealization::kPerLayer}) {
    opt.realization = r;
    JointsByHidden M;
    CriticStep s;
    ComputeCriticStep(opt, in, &M, &s);
    EXPECT_TRUE(s.flags & kOutputLayerSkipped);
    EXPECT_TRUE(s.flags & kNoCriticStep);
    EXPECT_TRUE(s.dW_out.allFinite() && s.dW_in.allFinite());
    EXPECT_EQ(s.dW_out.norm() + s.dW_in.norm(), 0.0);
  }
}

TEST(CriticLaw, RankDeficientInputLayerRealisesTheLeastSquaresPart) {
  // h = 1: M is 6×1 (rank 1), so the input layer can only move λ̂ along M; the step is the
  // least-squares one, flagged, and finite.
  std::mt19937_64 rng(10);
  Case c = RandomCase(1, &rng);
  JointsByHidden M;
  ComputeCriticM(c.critic, c.eval, &M);
  CriticStep s;
  s.Reset(1);
  RealizeInputLayer(c.e, M, c.delta_ec, CriticTolerances{}, &s);
  EXPECT_TRUE(s.flags & kRankDeficient);
  // Realised change = projection of Δe_c onto span(M).
  const Eigen::MatrixXd gi = literal::InputGradient(c.critic, c.eval, c.e, KronMethod::kExplicit);
  const Vector6d realized = gi * Vec(s.dW_in);
  const Vector6d m = M.col(0);
  const Vector6d proj = m * (m.dot(c.delta_ec) / m.squaredNorm());
  EXPECT_LT((realized - proj).norm(), 1e-12);
}

TEST(CriticLaw, NamesRoundTripAndUnknownNamesAreRejected) {
  for (auto l : {CriticLaw::kLyapunov, CriticLaw::kGradient, CriticLaw::kCombined})
    EXPECT_EQ(CriticLawFromString(ToString(l)), l);
  for (auto r : {LyapunovRealization::kJoint, LyapunovRealization::kOutputOnly,
                 LyapunovRealization::kPerLayer})
    EXPECT_EQ(LyapunovRealizationFromString(ToString(r)), r);
  EXPECT_THROW(CriticLawFromString("dhp"), std::invalid_argument);
  EXPECT_THROW(LyapunovScalingFromString("x"), std::invalid_argument);
}

}  // namespace
}  // namespace lyapac::controller
