#pragma once
/// The estimates of the infinite-horizon cost J(k) (eq. 5) that the Lyapunov candidate L_c
/// (eq. 16) can use: the online evaluator takes kCritic or kBellman, the verification sweep
/// (verify/lyapunov.h) all four.

#include <string_view>

#include "common/enum_names.h"

namespace lyapac::lyapunov {

/// Which estimate replaces the infinite-horizon cost J(k) (eq. 5) in L_c (eq. 16).
enum class CostToGo {
  /// J_N(k) = Σ_{i=k}^{k+N−1} ψ(i) along a rollout of the scenario's own AC controller (learning
  /// included) from the state, N = horizon_steps; then ΔJ = ψ(k+N) − ψ(k).
  kRollout,
  /// The critic's own estimate: λ̂ ≈ ∂J/∂q (eq. 7), so J(k+1) − J(k) ≈ ½(λ̂(k) + λ̂'(k+1))ᵀ
  /// (q(k+1) − q(k)) (trapezoid, λ̂' at the updated weights); J(k) := 0 (a common constant).
  kCritic,
  /// The identity the appendix uses, J(k) = ψ(k) + J(k+1) (eq. 6), i.e. ΔJ = −ψ(k) exactly;
  /// J(k+1) := 0 (a common constant).
  kBellman,
  /// The finite-horizon optimal cost-to-go from the ground truth (solvers/, Ipopt):
  /// J(k) = V_N(q(k)) and J(k+1) = V_N(q(k+1)), the minimum of Σ_{i<N} ψ over N steps of the
  /// plant (eq. 1) from the state, N = horizon_steps, joint speed limits enforced when the
  /// scenario limits speeds, no position limits (the verified closed loop has none). Both
  /// problems track the state's shifted reference and share one feed-forward sequence: u_d of
  /// the scenario's rule along one IK joint path q_r(0..N+1) from q(k) (solvers/ground_truth.h),
  /// J(k) on u_d(0..N−1) and J(k+1) on u_d(1..N), so that V_N(k) ≤ ψ̃(k) + V_N(k+1) holds for
  /// every command (ψ̃: ψ with u_d(0)). Two Ipopt solves per state: for small sweeps.
  kGroundTruth,
};
/// The names of CostToGo values (common/enum_names.h).
inline constexpr common::EnumName<CostToGo> kCostToGoNames[] = {
    {CostToGo::kRollout, "rollout"},
    {CostToGo::kCritic, "critic"},
    {CostToGo::kBellman, "bellman"},
    {CostToGo::kGroundTruth, "ground_truth"},
};
std::string_view ToString(CostToGo c);
CostToGo CostToGoFromString(std::string_view name);

}  // namespace lyapac::lyapunov
