#pragma once
/// Design constants of the stability analysis (paper Sec. III, Assumptions 1-2, eq. 21, eq. 22):
/// λ_J, ‖Q‖, ‖R‖, ‖R⁻¹‖, K_J, σ_M, ρ_M, φ_cM, ε_cM, the Γ condition and the UUB radii.

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "common/enum_names.h"
#include "controller/controller.h"
#include "controller/spec.h"
#include "lyapunov/constants.h"
#include "ur/types.h"

namespace lyapac::verify {

/// How φ_cM (bound on the ideal critic weights) and ε_cM (critic approximation error) are
/// estimated. The paper calls them "known positive constants" and gives no values.
enum class CriticBoundMethod {
  /// Run the scenario's closed loop; with the final critic input layer fixed, least-squares fit
  /// the output layer W_co to the co-state targets λ(k) = −JᵀQe(k) + λ̂(k+1) (eq. 13) along
  /// the run. φ_cM = ‖W_co‖₂ of the fit, ε_cM = max_k ‖W_coᵀσ(k) − λ(k)‖ (the fit residual).
  kFitAlongRun,
  /// Run the scenario's closed loop and take the trained critic as the ideal one: φ_cM =
  /// max_k ‖Ŵ_co(k)‖₂ along the run, and since then ε_c(k) = λ(k) − Ŵ_coᵀσ(k) = −e_c(k)
  /// (eq. 13, eq. 15), ε_cM = max_k ‖e_c(k)‖. The default: no ill-conditioned fit.
  kTrainedWeights,
  /// Values given in the options (phi_cM, eps_cM).
  kGiven,
};
/// The names of CriticBoundMethod values (common/enum_names.h).
inline constexpr common::EnumName<CriticBoundMethod> kCriticBoundMethodNames[] = {
    {CriticBoundMethod::kTrainedWeights, "trained_weights"},
    {CriticBoundMethod::kFitAlongRun, "fit_along_run"},
    {CriticBoundMethod::kGiven, "given"},
};
std::string_view ToString(CriticBoundMethod m);
CriticBoundMethod CriticBoundMethodFromString(std::string_view name);

/// Options of ComputeDesignConstants.
struct ConstantsOptions {
  int jacobian_samples = 20000;       ///< uniform draws of q in the joint box for max ‖J(q)‖₂
  int refine_starts = 6;              ///< best draws refined by NLopt (LN_BOBYQA)
  int refine_max_evaluations = 1500;  ///< per refinement start
  std::uint64_t seed = 1;             ///< fixes the draws
  /// Γ used by the analysis: if gamma > 0 it is taken as given, otherwise Γ = gamma_factor ×
  /// Γ_min. The paper never states its Γ (Sec. III: "Γ > 0 is a design parameter").
  double gamma = 0.0;
  double gamma_factor = 2.0;  ///< [1], > 1 so that the first term of (eq. 21) is negative
  CriticBoundMethod critic_bound_method = CriticBoundMethod::kTrainedWeights;
  double phi_cM = 0.0;          ///< used with kGiven
  double eps_cM = 0.0;          ///< used with kGiven
  double fit_duration_s = 0.0;  ///< closed-loop run of the fit; ≤ 0 → the scenario's duration
  /// The registered controller whose critic the constants describe: one that learns (the
  /// paper's claims are about its actor-critic, "ac" with the scenario's critic law).
  std::string controller = "ac";
  /// Throws nothing; writes "field: expected X, got Y" to *why.
  bool IsValid(std::string* why) const;
};

/// Computes every constant for the run (its plant, reference and options.controller's critic).
/// Throws std::invalid_argument on invalid options or a controller that does not learn.
lyapunov::DesignConstants ComputeDesignConstants(const controller::RunSpec& run,
                                                 const ConstantsOptions& options);

/// The registered controller `name` built for the run, when what it builds learns (actor and
/// critic networks, a critic law). Throws std::invalid_argument naming `field` otherwise.
std::unique_ptr<controller::KinematicController> MakeLearningController(
    const controller::RunSpec& run, const std::string& name, const std::string& field);

}  // namespace lyapac::verify
