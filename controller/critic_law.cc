#include "controller/critic_law.h"

#include <cmath>
#include <stdexcept>

#include "controller/linalg.h"
#include "controller/registry.h"

namespace lyapac::controller {

std::string_view ToString(CriticLaw v) { return common::NameOf<CriticLaw>(kCriticLawNames, v); }

CriticLaw CriticLawFromString(std::string_view name) {
  return common::ValueOf<CriticLaw>(kCriticLawNames, name, "critic_law");
}

std::string_view ToString(LyapunovRealization v) {
  return common::NameOf<LyapunovRealization>(kLyapunovRealizationNames, v);
}

LyapunovRealization LyapunovRealizationFromString(std::string_view name) {
  return common::ValueOf<LyapunovRealization>(kLyapunovRealizationNames, name,
                                              "lyapunov_realization");
}

std::string_view ToString(LyapunovScaling v) {
  return common::NameOf<LyapunovScaling>(kLyapunovScalingNames, v);
}

LyapunovScaling LyapunovScalingFromString(std::string_view name) {
  return common::ValueOf<LyapunovScaling>(kLyapunovScalingNames, name, "lyapunov_scaling");
}

void CriticStep::Reset(int h) {
  dW_in.setZero(kTaskDim, h);
  dW_out.setZero(h, kNumJoints);
  delta_ec.setZero();
  flags = kCriticOk;
}

bool CriticLawOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (!(xi > 0.0) || !std::isfinite(xi)) return fail("xi: expected a finite value > 0");
  if (!(gradient_rate >= 0.0) || !std::isfinite(gradient_rate)) {
    return fail("critic_learning_rate: expected a finite value >= 0");
  }
  if (!(tolerances.critic_error >= 0.0) || !(tolerances.layer_norm_sq >= 0.0) ||
      !(tolerances.eigen_rel > 0.0 && tolerances.eigen_rel < 1.0)) {
    return fail(
        "critic tolerances: expected critic_error >= 0, layer_norm_sq >= 0, 0 < eigen_rel < 1");
  }
  return true;
}

Vector6d LyapunovCriticErrorChange(double xi, const Vector3d& G_minus_Gd, const Vector3d& e_next,
                                   const Vector6d& e_c, const CriticTolerances& tol,
                                   std::uint32_t* flags) {
  const double ec_sq = e_c.squaredNorm();
  if (!(std::sqrt(ec_sq) > tol.critic_error)) {
    *flags |= kSmallCriticError;
    return Vector6d::Zero();
  }
  const double a = G_minus_Gd.dot(e_next);
  return (-2.0 * a / (xi * ec_sq)) * e_c;
}

void ComputeCriticM(const Network& critic, const NetworkEval& eval, JointsByHidden* M) {
  const int h = critic.hidden();
  M->resize(kNumJoints, h);
  M->noalias() = critic.W_out.transpose() * eval.ds.asDiagonal();
}

void RealizeOutputLayer(const HiddenVector& s, const Vector6d& delta_ec,
                        const CriticTolerances& tol, CriticStep* step) {
  const double s_sq = s.squaredNorm();
  if (!(s_sq > tol.layer_norm_sq)) {
    step->flags |= kOutputLayerSkipped;
    return;
  }
  step->dW_out.noalias() += (1.0 / s_sq) * s * delta_ec.transpose();
}

void RealizeInputLayer(const Vector3d& e, const JointsByHidden& M, const Vector6d& delta_ec,
                       const CriticTolerances& tol, CriticStep* step) {
  const double e_sq = e.squaredNorm();
  if (!(e_sq > tol.layer_norm_sq)) {
    step->flags |= kInputLayerSkipped;
    return;
  }
  // M⁺ Δe_c = Mᵀ (M Mᵀ)⁺ Δe_c, with (M Mᵀ)⁺ from a 6×6 symmetric eigen decomposition, or by
  // Cholesky when M Mᵀ is provably well conditioned (then (M Mᵀ)⁺ = (M Mᵀ)⁻¹).
  // lazyProduct: a coefficient-based 6×6 product, without the GEMM kernel's packing overhead.
  const Matrix6d MMt = M.lazyProduct(M.transpose());
  Vector6d y;
  if (!CholeskySolveIfWellConditioned<6>(MMt, tol.eigen_rel, 0.0, delta_ec, &y)) {
    Matrix6d MMt_pinv;
    const int rank = SymmetricPseudoInverse<6>(MMt, tol.eigen_rel, &MMt_pinv);
    if (rank < kNumJoints) step->flags |= kRankDeficient;
    if (rank == 0) {
      step->flags |= kInputLayerSkipped;
      return;
    }
    y.noalias() = MMt_pinv * delta_ec;
  }
  HiddenVector v;
  v.noalias() = M.transpose() * y;
  step->dW_in.noalias() += (1.0 / e_sq) * e * v.transpose();
}

void RealizeJoint(const HiddenVector& s, const Vector3d& e, const JointsByHidden& M,
                  const Vector6d& delta_ec, const CriticTolerances& tol, CriticStep* step) {
  const double s_sq = s.squaredNorm();
  const double e_sq = e.squaredNorm();
  const bool use_out = s_sq > tol.layer_norm_sq;
  const bool use_in = e_sq > tol.layer_norm_sq;
  if (!use_out) step->flags |= kOutputLayerSkipped;
  if (!use_in) step->flags |= kInputLayerSkipped;
  if (!use_out && !use_in) return;
  Matrix6d A = Matrix6d::Zero();
  if (use_out) A.diagonal().setConstant(s_sq);
  if (use_in) A.noalias() += e_sq * M.lazyProduct(M.transpose());
  // With the output layer in use A ⪰ ‖σ‖² I, so λ_min ≥ ‖σ‖²: A is nearly always provably well
  // conditioned and solved by Cholesky (A⁺ = A⁻¹); otherwise the eigen pseudo-inverse.
  Vector6d y;
  if (!CholeskySolveIfWellConditioned<6>(A, tol.eigen_rel, use_out ? s_sq : 0.0, delta_ec, &y)) {
    Matrix6d A_pinv;
    const int rank = SymmetricPseudoInverse<6>(A, tol.eigen_rel, &A_pinv);
    if (rank < kNumJoints) step->flags |= kRankDeficient;
    if (rank == 0) return;
    y.noalias() = A_pinv * delta_ec;
  }
  if (use_out) step->dW_out.noalias() += s * y.transpose();
  if (use_in) {
    HiddenVector v;
    v.noalias() = M.transpose() * y;
    step->dW_in.noalias() += e * v.transpose();
  }
}

void AddGradientStep(const HiddenVector& s, const Vector3d& e, const JointsByHidden& M,
                     const Vector6d& e_c, double alpha, CriticStep* step) {
  step->dW_out.noalias() -= alpha * s * e_c.transpose();
  HiddenVector v;
  v.noalias() = M.transpose() * e_c;
  step->dW_in.noalias() -= alpha * e * v.transpose();
}

void ApplyLyapunovLaw(const CriticLawOptions& options, const CriticUpdateInputs& in,
                      const JointsByHidden& M, CriticStep* step) {
  const NetworkEval& ev = *in.eval_k;
  Vector6d delta_ec = LyapunovCriticErrorChange(options.xi, in.G_minus_Gd, in.e_next, in.e_c,
                                                options.tolerances, &step->flags);
  step->delta_ec = delta_ec;
  if (step->flags & kSmallCriticError) {
    step->flags |= kNoCriticStep;
    return;
  }
  // (eq. 37) as printed scales the minimum-norm step by ¼ (see LyapunovScaling).
  if (options.scaling == LyapunovScaling::kPrinted) delta_ec *= 0.25;
  switch (options.realization) {
    case LyapunovRealization::kJoint:
      RealizeJoint(ev.s, in.e, M, delta_ec, options.tolerances, step);
      break;
    case LyapunovRealization::kOutputOnly:
      RealizeOutputLayer(ev.s, delta_ec, options.tolerances, step);
      break;
    case LyapunovRealization::kPerLayer:
      RealizeOutputLayer(ev.s, delta_ec, options.tolerances, step);
      RealizeInputLayer(in.e, M, delta_ec, options.tolerances, step);
      break;
  }
  const bool out_skipped = step->flags & kOutputLayerSkipped;
  const bool in_skipped = step->flags & kInputLayerSkipped;
  if ((options.realization == LyapunovRealization::kOutputOnly && out_skipped) ||
      (out_skipped && in_skipped)) {
    step->flags |= kNoCriticStep;
  }
}

void ApplyGradientLaw(const CriticLawOptions& options, const CriticUpdateInputs& in,
                      const JointsByHidden& M, CriticStep* step) {
  AddGradientStep(in.eval_k->s, in.e, M, in.e_c, options.gradient_rate, step);
  step->flags &= ~static_cast<std::uint32_t>(kNoCriticStep);
}

void ApplyCombinedLaw(const CriticLawOptions& options, const CriticUpdateInputs& in,
                      const JointsByHidden& M, CriticStep* step) {
  ApplyLyapunovLaw(options, in, M, step);
  ApplyGradientLaw(options, in, M, step);
}

void ComputeCriticStep(const CriticLawOptions& options, const CriticUpdateInputs& in,
                       JointsByHidden* M, CriticStep* step) {
  const Network& critic = *in.critic;
  step->Reset(critic.hidden());
  ComputeCriticM(critic, *in.eval_k, M);
  if (const CriticLawEntry* law = FindCriticLaw(options.law)) law->apply(options, in, *M, step);
}

}  // namespace lyapac::controller
