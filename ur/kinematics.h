#pragma once
/// Forward kinematics and Jacobians of a UrModel. Allocation-free: every result is a
/// fixed-size member of Ur10Data, created once and reused each step.

#include <Eigen/Core>
#include <array>

#include "ur/model.h"
#include "ur/types.h"

namespace lyapac::ur {

/// Per-step kinematic results and scratch for one model. Create once with the model.
struct Ur10Data {
  explicit Ur10Data(const UrModel& model);

  /// Joint frames i = 0..6 in the reporting frame: origin p_i and rotation R_i. Joint i+1 rotates
  /// about R_i.col(2) through p_i (i = 0..5); frame 6 is the flange. Nominal DH: frame i is DH
  /// frame i (R_0, p_0 the base transform). Calibrated chain: frame i (i < 6) is joint i+1's
  /// origin frame (parent link · O_{i+1}), before its rotation.
  std::array<Matrix3d, kNumJoints + 1> R_Bi;
  std::array<Vector3d, kNumJoints + 1> p_Bi;
  /// Tool (TCP) pose in the reporting frame B: position [m] and rotation.
  Vector3d p_BE = Vector3d::Zero();
  Matrix3d R_BE = Matrix3d::Identity();
  /// Position Jacobian ∂p_BE/∂q (3×6), [m/rad]. Set by ComputeKinematics.
  Matrix36d J_position = Matrix36d::Zero();
  /// Geometric Jacobian (6×6): rows 0-2 linear velocity of the TCP, rows 3-5 angular velocity,
  /// both expressed in B. Set by ComputeKinematics.
  Matrix6d J_geometric = Matrix6d::Zero();

  // Cached cos/sin of each α_i.
  std::array<double, kNumJoints> cos_alpha{};
  std::array<double, kNumJoints> sin_alpha{};
  // Calibrated chain only: joint origins O_i as rotation and translation in the parent link.
  std::array<Matrix3d, kNumJoints> R_origin{};
  std::array<Vector3d, kNumJoints> p_origin{};
};

/// Computes the joint frames and the TCP pose for joint angles q [rad] (6). Precondition:
/// data was created from model.
void ComputeForwardKinematics(const UrModel& model, const Eigen::Ref<const Vector6d>& q,
                              Ur10Data* data);

/// Computes forward kinematics and both Jacobians at q [rad].
void ComputeKinematics(const UrModel& model, const Eigen::Ref<const Vector6d>& q, Ur10Data* data);

/// H [m]: a bound on the second derivative of the TCP position over all q,
/// ‖D²f(q)[v, v]‖ ≤ H ‖v‖² for every q and v, computed from the model's own table. For a
/// revolute chain ∂²p/∂q_i∂q_j = z_i × (z_j × (p − o_j)) (i ≤ j, o_j a point of joint j's axis),
/// so its norm is at most L_max(i,j) with L_j ≥ ‖p − o_j‖: nominal DH,
/// L_j = Σ_{i≥j} (|a_i| + |d_i|) + ‖tool translation‖ (o_j the origin of DH frame j−1);
/// calibrated chain, L_j = Σ_{i>j} ‖xyz_i‖ + ‖tool translation‖ (o_j the origin of joint j);
/// then ‖D²f[v, v]‖ ≤ |v|ᵀ M |v| ≤ λ_max(M) ‖v‖² with M_ij = L_max(i,j), and λ_max(M) is at most
/// M's largest row sum (Gershgorin; M is symmetric and non-negative). Every sum is rounded
/// upward (std::nextafter), so the returned value is an upper bound of the exact one.
double FkSecondDerivativeBound(const UrModel& model);
/// An upper bound of ‖J_pos(q)‖₂ over all q (rounded up): ‖J‖_F ≤ √(Σ_i L_i²) with L_i the
/// reach beyond joint i (as in FkSecondDerivativeBound). What a joint-space disturbance w moves
/// the tool by, ‖J w‖ ≤ this · ‖w‖, to first order.
double PositionJacobianBound(const UrModel& model);

/// Homogeneous 4×4 TCP pose from data (after ComputeForwardKinematics).
Matrix4d TcpTransform(const Ur10Data& data);

}  // namespace lyapac::ur
