#pragma once
/// Second derivatives of the UR TCP position with respect to the joint angles.
///
/// For a revolute chain with joint axes z_i and origins o_i (both in the reporting frame B,
/// joint i rotating about z_i through o_i) the position Jacobian column is
/// J_i = z_i × (p_E − o_i). Differentiating once more, for i ≤ j:
///   ∂z_j/∂q_i = z_i × z_j (i < j; zero for i = j, where z_i × z_j = 0 anyway),
///   ∂(p_E − o_j)/∂q_i = z_i × (p_E − o_i) − z_i × (o_j − o_i) = z_i × (p_E − o_j),
/// so ∂J_j/∂q_i = (z_i × z_j) × r_j + z_j × (z_i × r_j) with r_j = p_E − o_j, which the Jacobi
/// identity collapses to
///   ∂²p_E/∂q_i∂q_j = z_i × (z_j × r_j) = z_i × J_j   (i ≤ j),
/// and the symmetric entry for i > j. Only joints earlier in the chain move an axis, which is
/// why the lower index always supplies the rotation axis.

#include <Eigen/Core>
#include <array>

#include "ur/kinematics.h"
#include "ur/types.h"

namespace lyapac::ur {

/// Hessian tensor of the TCP position: H[a](i, j) = ∂²p_a/∂q_i∂q_j [m/rad²], a = x, y, z,
/// in the frame of data (B). Precondition: ComputeKinematics ran on data.
void ComputePositionHessian(const ur::Ur10Data& data, std::array<Matrix6d, kTaskDim>* H);

/// Contraction Σ_a w_a ∂²p_a/∂q² (6×6, symmetric) for a weight w (3) in frame B, without
/// forming the tensor. Precondition: ComputeKinematics ran on data.
void ComputeWeightedPositionHessian(const ur::Ur10Data& data, const Eigen::Ref<const Vector3d>& w,
                                    Matrix6d* H_w);

/// σ_min(J_pos) and its gradient ∇σ_min [m/rad²]: with v the unit eigenvector of the smallest
/// eigenvalue λ of M = J Jᵀ (assumed simple), ∂λ/∂q_i = vᵀ (∂M/∂q_i) v = 2 vᵀ (∂J/∂q_i) Jᵀ v =
/// 2 (H_v Jᵀ v)_i with H_v = Σ_a v_a ∂²p_a/∂q² (ComputeWeightedPositionHessian), and
/// ∇σ_min = ∇λ / (2 σ_min). Returns σ_min; at a singular J (λ ≤ 0) returns 0 and a zero
/// gradient. Allocation-free. Precondition: ComputeKinematics ran on data.
double PositionSigmaMinGradient(const ur::Ur10Data& data, Vector6d* grad);

}  // namespace lyapac::ur
