#pragma once
/// Design constants of the stability analysis (paper Sec. III, Assumptions 1-2, eq. 21, eq. 22):
/// λ_J, ‖Q‖, ‖R‖, ‖R⁻¹‖, K_J, σ_M, ρ_M, φ_cM, ε_cM, the Γ condition and the UUB radii.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "scenarios/scenario.h"
#include "ur10/types.h"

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
  /// Throws nothing; writes "field: expected X, got Y" to *why.
  bool IsValid(std::string* why) const;
};

/// The constants of Assumptions 1-2, (eq. 21) and (eq. 22) for one scenario.
struct DesignConstants {
  double sample_time_s = 0.0;  ///< T
  double xi = 0.0;             ///< Ξ
  int hidden_units = 0;        ///< h
  double lambda_J = 0.0;       ///< max ‖J(q)‖₂ over the joint box (sampled + refined) [m/rad]
  double lambda_J_sampled = 0.0;                ///< best value of the sampling stage alone
  Vector6d lambda_J_argmax = Vector6d::Zero();  ///< maximiser q [rad]
  int lambda_J_evaluations = 0;
  double norm_Q = 0.0, norm_R = 0.0, norm_R_inv = 0.0;  ///< spectral norms
  double K_J = 0.0;  ///< T² λ_J ‖R⁻¹‖ (eq. 22), also the bound on ‖D(k)‖ = ‖T² J R⁻¹‖
  double sigma_M = 0.0, rho_M = 0.0;  ///< sup ‖σ(·)‖, sup ‖ρ(·)‖ = √h for sigmoid and tanh
  double phi_cM = 0.0, eps_cM = 0.0;
  std::string critic_bound_method;
  std::string critic_bound_note;  ///< how φ_cM, ε_cM were obtained (for the report)
  double gamma_min = 0.0;         ///< 2(1 + ‖Q‖²K_J²λ_J²)/‖Q‖ (Sec. III, after eq. 21)
  double gamma = 0.0;             ///< Γ used
  double r_e = 0.0;               ///< UUB radius for ‖e‖ (eq. 22) [m]; +inf if Γ ≤ Γ_min
  double r_ue = 0.0;              ///< UUB radius for ‖u_e‖ (eq. 22) [rad/s]
};

nlohmann::json ToJson(const DesignConstants& c);
/// Inverse of ToJson; throws std::invalid_argument naming a missing field.
DesignConstants DesignConstantsFromJson(const nlohmann::json& j);

/// Computes every constant for the scenario. Throws std::invalid_argument on invalid options.
DesignConstants ComputeDesignConstants(const scenarios::Scenario& scenario,
                                       const ConstantsOptions& options);

/// Γ_min = 2(1 + ‖Q‖² K_J² λ_J²)/‖Q‖ (Sec. III).
double GammaMin(double norm_Q, double K_J, double lambda_J);
/// Fills c->r_e and c->r_ue from (eq. 22) with the other fields of c.
void ComputeUubRadii(DesignConstants* c);

/// Spectral norm (largest singular value) of a 3×6 matrix.
double SpectralNorm36(const Matrix36d& A);

}  // namespace lyapac::verify
