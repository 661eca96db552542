#pragma once
/// Critic weight update laws in structured (closed) form, allocation-free.
///
/// Notation (docs/design.md "Notation"): the critic is λ̂ = W_coᵀ σ(W_ciᵀ e) with W_ci ∈ R^{n×h},
/// W_co ∈ R^{h×m}. ∇ = ∂λ̂/∂vec(W) (column-major vec). By Lemma 1 (eq. 30):
///   ∇_o = I_m ⊗ σᵀ                        (eq. 32), so ∇_o⁺ Δe_c = vec(σ Δe_cᵀ)/‖σ‖²,
///   ∇_i = M (I_h ⊗ eᵀ),  M = W_coᵀ diag(σ')   (eq. 39), so ∇_i⁺ Δe_c = vec(e (M⁺Δe_c)ᵀ)/‖e‖²,
///   ∇∇ᵀ = ‖σ‖² I_m + ‖e‖² M Mᵀ for both layers jointly.
/// The dense forms, as the appendix writes them, are in critic_law_literal.h for tests and
/// benchmarks.

#include <cstdint>
#include <string>
#include <string_view>

#include "common/enum_names.h"
#include "controller/network.h"
#include "ur/types.h"

namespace lyapac::controller {

/// Which critic law runs (registered, with its name and apply function, in
/// controller/registry.h).
enum class CriticLaw {
  kLyapunov,  ///< the paper's law (eq. 19, eq. 20, eq. 28), in its consistent reading
  kGradient,  ///< standard gradient (DHP/SNAC-style): W ← W − α ∇ᵀ e_c
  kCombined,  ///< the sum of both steps, computed at the same weights
};
/// The names of CriticLaw values (common/enum_names.h), in the order of the registry's listing.
inline constexpr common::EnumName<CriticLaw> kCriticLawNames[] = {
    {CriticLaw::kLyapunov, "lyapunov"},
    {CriticLaw::kGradient, "gradient"},
    {CriticLaw::kCombined, "combined"},
};
std::string_view ToString(CriticLaw law);
CriticLaw CriticLawFromString(std::string_view name);

/// How the Lyapunov Δe_c is realised in weight space.
enum class LyapunovRealization {
  kJoint,       ///< one minimum-norm step over both layers, ∇ = [∇_o ∇_i] (default)
  kOutputOnly,  ///< output layer only (eq. 38)
  kPerLayer,    ///< (eq. 38) and (eq. 43) each realising the whole Δe_c (moves λ̂ by ≈ 2Δe_c)
};
/// The names of LyapunovRealization values (common/enum_names.h).
inline constexpr common::EnumName<LyapunovRealization> kLyapunovRealizationNames[] = {
    {LyapunovRealization::kJoint, "joint"},
    {LyapunovRealization::kOutputOnly, "output_only"},
    {LyapunovRealization::kPerLayer, "per_layer"},
};
std::string_view ToString(LyapunovRealization r);
LyapunovRealization LyapunovRealizationFromString(std::string_view name);

/// Scaling of the Lyapunov step.
enum class LyapunovScaling {
  kConsistent,  ///< Δvec(W) = ∇⁺ Δe_c, which realises (eq. 36) exactly
  kPrinted,  ///< (eq. 37) as printed: −𝔖⁺∇ᵀ(…) with 𝔖 = 2∇ᵀ∇, i.e. ¼ ∇⁺ Δe_c
};
/// The names of LyapunovScaling values (common/enum_names.h).
inline constexpr common::EnumName<LyapunovScaling> kLyapunovScalingNames[] = {
    {LyapunovScaling::kConsistent, "consistent"},
    {LyapunovScaling::kPrinted, "printed"},
};
std::string_view ToString(LyapunovScaling s);
LyapunovScaling LyapunovScalingFromString(std::string_view name);

/// Bit flags describing degenerate cases met by one critic update (all tested).
enum CriticFlag : std::uint32_t {
  kCriticOk = 0,
  kSmallCriticError = 1u << 0,  ///< ‖e_c‖ ≤ tol: Δe_c of (eq. 28) undefined, Lyapunov step skipped
  kOutputLayerSkipped = 1u << 1,  ///< ‖σ‖² ≤ tol: output layer cannot move λ̂
  kInputLayerSkipped = 1u << 2,   ///< ‖e‖² ≤ tol: input layer cannot move λ̂
  kRankDeficient = 1u << 3,  ///< the m×m system was singular: least-squares part realised only
  kNoCriticStep = 1u << 4,   ///< nothing could be realised (every layer skipped)
};

/// Weight increments of one critic update.
struct CriticStep {
  InputWeights dW_in;                    ///< n × h
  OutputWeights dW_out;                  ///< h × m
  Vector6d delta_ec = Vector6d::Zero();  ///< the Δe_c the Lyapunov law asked for
  std::uint32_t flags = kCriticOk;

  /// Sets h and zeroes both increments.
  void Reset(int h);
};

/// Tolerances of the degenerate-case rules.
struct CriticTolerances {
  double critic_error = 1e-12;   ///< ‖e_c‖ below which (eq. 28) is not applied
  double layer_norm_sq = 1e-24;  ///< ‖σ‖², ‖e‖² below which a layer is skipped
  double eigen_rel = 1e-12;      ///< eigenvalues below eigen_rel·λ_max are dropped in (·)⁺
};

/// (eq. 28), consistent reading: Δe_c = −2 Ξ⁻¹ [(G − G_d)ᵀ e(k+1)] e_c / ‖e_c‖².
/// Departs from the printed (eq. 28), whose e(k+1)(G − G_d)ᵀ is n×n and cannot multiply
/// e_c ∈ R^m: the trace condition of (eq. 24) is the scalar Ξ e_cᵀΔe_c = −2 (G − G_d)ᵀ e(k+1),
/// and this is its minimum-norm solution. Returns zero and sets kSmallCriticError when
/// ‖e_c‖ ≤ tol.
Vector6d LyapunovCriticErrorChange(double xi, const Vector3d& G_minus_Gd, const Vector3d& e_next,
                                   const Vector6d& e_c, const CriticTolerances& tol,
                                   std::uint32_t* flags);

/// M = W_coᵀ diag(σ'(Z)) (m × h) from a critic evaluation.
void ComputeCriticM(const Network& critic, const NetworkEval& eval, JointsByHidden* M);

/// Output layer realises Δe_c: ΔW_co = σ Δe_cᵀ / ‖σ‖² (eq. 37 with 𝔖 pseudo-inverted).
void RealizeOutputLayer(const HiddenVector& s, const Vector6d& delta_ec,
                        const CriticTolerances& tol, CriticStep* step);
/// Input layer realises Δe_c: ΔW_ci = e (M⁺ Δe_c)ᵀ / ‖e‖² (eq. 43 with 𝔖 pseudo-inverted).
void RealizeInputLayer(const Vector3d& e, const JointsByHidden& M, const Vector6d& delta_ec,
                       const CriticTolerances& tol, CriticStep* step);
/// Both layers jointly: y = (‖σ‖² I + ‖e‖² M Mᵀ)⁺ Δe_c, ΔW_co = σ yᵀ, ΔW_ci = e (Mᵀ y)ᵀ.
void RealizeJoint(const HiddenVector& s, const Vector3d& e, const JointsByHidden& M,
                  const Vector6d& delta_ec, const CriticTolerances& tol, CriticStep* step);
/// Adds the gradient step −α ∇ᵀ e_c: ΔW_co −= α σ e_cᵀ, ΔW_ci −= α e (Mᵀ e_c)ᵀ.
void AddGradientStep(const HiddenVector& s, const Vector3d& e, const JointsByHidden& M,
                     const Vector6d& e_c, double alpha, CriticStep* step);

/// Everything the critic update needs at step k.
struct CriticUpdateInputs {
  const Network* critic = nullptr;
  const NetworkEval* eval_k = nullptr;  ///< critic evaluated at e(k)
  Vector3d e = Vector3d::Zero();        ///< e(k)
  Vector3d e_next = Vector3d::Zero();   ///< e(k+1) predicted (eq. 3)
  Vector3d G_minus_Gd = Vector3d::Zero();
  Vector6d e_c = Vector6d::Zero();  ///< critic error (eq. 15)
};

/// Critic-law configuration.
struct CriticLawOptions {
  CriticLaw law = CriticLaw::kLyapunov;
  LyapunovRealization realization = LyapunovRealization::kJoint;
  LyapunovScaling scaling = LyapunovScaling::kConsistent;
  double xi = 10.0;             ///< Ξ > 0, critic error gain (eq. 16)
  double gradient_rate = 0.01;  ///< α of the gradient law [1]
  CriticTolerances tolerances;
  bool IsValid(std::string* why) const;
};

/// The Lyapunov law's increments: Δe_c of (eq. 28) realised as options.realization and
/// options.scaling say. Adds to *step; sets the degenerate-case flags.
void ApplyLyapunovLaw(const CriticLawOptions& options, const CriticUpdateInputs& in,
                      const JointsByHidden& M, CriticStep* step);
/// The gradient law's increments, −α ∇ᵀ e_c with α = options.gradient_rate; clears
/// kNoCriticStep (the gradient step always exists).
void ApplyGradientLaw(const CriticLawOptions& options, const CriticUpdateInputs& in,
                      const JointsByHidden& M, CriticStep* step);
/// Both: the Lyapunov increments, then the gradient ones, at the same weights.
void ApplyCombinedLaw(const CriticLawOptions& options, const CriticUpdateInputs& in,
                      const JointsByHidden& M, CriticStep* step);

/// Computes the critic increments for the configured law (allocation-free). M is scratch.
void ComputeCriticStep(const CriticLawOptions& options, const CriticUpdateInputs& in,
                       JointsByHidden* M, CriticStep* step);

}  // namespace lyapac::controller
