#pragma once
/// A smooth measure of how far the TCP position Jacobian is from singular, for a barrier that
/// keeps a run where σ_min(J_pos) ≥ s (issue 27, item 3; docs/studies/issue-27-barrier, step S1).
///
/// With M = J Jᵀ (J = J_pos, 3×6) and eigenvalues λ₁ ≤ λ₂ ≤ λ₃,
///   h = det M / e₂(M) = 1 / tr(M⁻¹) = 1 / (1/λ₁ + 1/λ₂ + 1/λ₃),
/// e₂ the sum of M's principal 2×2 minors. σ_min² = λ₁ itself is not differentiable where
/// λ₁ = λ₂, which happens inside the paper's regions; h is a rational function of J, smooth
/// wherever rank J ≥ 2. Since 1/λ₁ ≤ tr M⁻¹ ≤ 3/λ₁,
///   h ≤ σ_min² ≤ 3h,
/// so {h ≥ s′²} ⊂ {σ_min ≥ s′}.
/// Gradient: ∂h = h² tr(M⁻¹ ∂M M⁻¹) with ∂M = ∂J Jᵀ + J ∂Jᵀ, so
///   ∂h/∂q_i = 2 h² ⟨M⁻² J, ∂J/∂q_i⟩_F,   (∂J/∂q_i)_{·j} = ∂²p/∂q_i∂q_j (ur/fk_hessian.h).
/// Third derivatives of the position, by the step of ur/fk_hessian.h once more: for i ≤ j ≤ k,
/// ∂z_j/∂q_i = z_i × z_j and ∂J_k/∂q_i = z_i × J_k, and the Jacobi identity turns
/// (z_i × z_j) × J_k + z_j × (z_i × J_k) into
///   ∂³p/∂q_i∂q_j∂q_k = z_i × (z_j × J_k)   (i ≤ j ≤ k; symmetric in its indices).
/// h is invariant under q₁ (and under q₆ when the tool point is on the flange's axis).

#include <Eigen/Core>
#include <array>

#include "ur/kinematics.h"
#include "ur/types.h"

namespace lyapac::ur {

/// h = 1/tr((J Jᵀ)⁻¹) [m²/rad²] and, when grad is not null, ∇h [m²/rad³] at the kinematics of
/// data. Returns 0 (and a zero gradient) where J Jᵀ is not positive definite (rank J < 3).
/// Allocation-free. Precondition: ComputeKinematics ran on data.
double BarrierMeasure(const Ur10Data& data, Vector6d* grad = nullptr);

/// Third-derivative tensor of the TCP position: (*D3)[a][i](j, k) = ∂³p_a/∂q_i∂q_j∂q_k [m/rad³],
/// in the frame of data. Allocation-free. Precondition: ComputeKinematics ran on data.
void ComputePositionThirdDerivative(const Ur10Data& data,
                                    std::array<std::array<Matrix6d, kNumJoints>, kTaskDim>* D3);

}  // namespace lyapac::ur
