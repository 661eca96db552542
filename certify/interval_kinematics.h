#pragma once
/// Interval forward kinematics and position Jacobian of a ur::UrModel over a joint box, for
/// the certificate (certify/certify.h). Not in the paper.
///
/// Every entry encloses the exact value of the model's DH chain (the doubles of the model taken
/// as exact reals) for every q in the box: sines and cosines by valid enclosures, products with
/// outward rounding (certify/interval.h). To limit the wrapping effect the TCP position is
/// accumulated from the tool backwards, s_i = Rz(θ)(Rx(α) s_{i+1} + (a, 0, d)) with joint i+1's
/// θ, α, a, d (s_i: the TCP relative to frame i's origin, in frame i, whose z axis is joint
/// i+1's), and column i of the Jacobian is R_Bi (e_z × s_i): one rotation applied to a cross
/// product of local vectors instead of a difference of two wrapped positions.

#include <array>

#include "certify/interval.h"
#include "ur/model.h"
#include "ur/types.h"

namespace lyapac::certify {

/// An interval 3-vector.
using IVec3 = std::array<Interval, 3>;
/// An interval 3×3 matrix, row-major: m[r][c].
using IMat3 = std::array<std::array<Interval, 3>, 3>;
/// A joint box: one interval per joint [rad].
using JointBox = std::array<Interval, kNumJoints>;

/// Interval TCP position and position Jacobian over a joint box.
struct IntervalKinematics {
  IVec3 p_BE{};                           ///< TCP position in the reporting frame [m]
  std::array<IVec3, kNumJoints> J_col{};  ///< column j of ∂p_BE/∂q [m/rad]
  /// Joint j's axis z_j (unit) in the reporting frame: J_col[j] = z_j × (p_BE − o_j).
  std::array<IVec3, kNumJoints> z{};
  /// Entry (r, c) of the position Jacobian.
  const Interval& J(int r, int c) const { return J_col[c][r]; }
};

/// Encloses p_BE(q) and J_position(q) for every q in the box. Precondition: model.IsValid().
void ComputeIntervalKinematics(const ur::UrModel& model, const JointBox& q,
                               IntervalKinematics* out);

/// Interval 3×3 matrix product A·B.
IMat3 Multiply(const IMat3& A, const IMat3& B);
/// Interval matrix-vector product A·v.
IVec3 Multiply(const IMat3& A, const IVec3& v);

}  // namespace lyapac::certify
