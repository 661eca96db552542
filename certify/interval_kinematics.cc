#include "certify/interval_kinematics.h"

namespace lyapac::certify {

IMat3 Multiply(const IMat3& A, const IMat3& B) {
  IMat3 C;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      C[r][c] = A[r][0] * B[0][c] + A[r][1] * B[1][c] + A[r][2] * B[2][c];
    }
  }
  return C;
}

IVec3 Multiply(const IMat3& A, const IVec3& v) {
  IVec3 w;
  for (int r = 0; r < 3; ++r) w[r] = A[r][0] * v[0] + A[r][1] * v[1] + A[r][2] * v[2];
  return w;
}

namespace {

IMat3 PointMatrix(const Matrix3d& M) {
  IMat3 A;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) A[r][c] = Interval(M(r, c));
  }
  return A;
}

// One DH joint over an angle interval: Rloc = Rz(θ) Rx(α) and the pieces of the recursion.
struct IntervalJoint {
  Interval ct, st, ca, sa;
  IMat3 R;  // Rz(θ) Rx(α)
};

IntervalJoint MakeJoint(const ur::DhJoint& j, const Interval& q) {
  IntervalJoint o;
  const Interval theta = q + Interval(j.theta_offset_rad);
  o.ct = Cos(theta);
  o.st = Sin(theta);
  o.ca = Cos(Interval(j.alpha_rad));
  o.sa = Sin(Interval(j.alpha_rad));
  o.R = {{{o.ct, -(o.st * o.ca), o.st * o.sa},
          {o.st, o.ct * o.ca, -(o.ct * o.sa)},
          {Interval(0.0), o.sa, o.ca}}};
  return o;
}

// s_i = Rz(θ)(Rx(α) s_{i+1} + (a, 0, d)): the TCP expressed in frame i (the frame whose z is
// joint i+1's axis, origin p_Bi), from the TCP in frame i+1.
IVec3 Backward(const ur::DhJoint& dh, const IntervalJoint& j, const IVec3& s_next) {
  const Interval vx = s_next[0] + Interval(dh.a_m);
  const Interval vy = j.ca * s_next[1] - j.sa * s_next[2];
  const Interval vz = j.sa * s_next[1] + j.ca * s_next[2] + Interval(dh.d_m);
  return {j.ct * vx - j.st * vy, j.st * vx + j.ct * vy, vz};
}

}  // namespace

void ComputeIntervalKinematics(const ur::UrModel& model, const JointBox& q,
                               IntervalKinematics* out) {
  std::array<IntervalJoint, kNumJoints> joints;
  for (int i = 0; i < kNumJoints; ++i) joints[i] = MakeJoint(model.dh[i], q[i]);
  // The TCP in each joint frame, from the tool backwards: s[6] = tool translation in frame 6.
  std::array<IVec3, kNumJoints + 1> s;
  for (int r = 0; r < 3; ++r) s[kNumJoints][r] = Interval(model.T_flange_tool(r, 3));
  for (int i = kNumJoints - 1; i >= 0; --i) s[i] = Backward(model.dh[i], joints[i], s[i + 1]);
  // Frame rotations forward: R_B0 = base, R_B(i+1) = R_Bi Rloc_i; column i = R_Bi (e_z × s_i).
  const Matrix4d T0 = model.BaseTransform();
  IMat3 R = PointMatrix(T0.topLeftCorner<3, 3>());
  const IVec3 p0 = Multiply(R, s[0]);
  for (int r = 0; r < 3; ++r) out->p_BE[r] = Interval(T0(r, 3)) + p0[r];
  for (int i = 0; i < kNumJoints; ++i) {
    const IVec3 zs{-s[i][1], s[i][0], Interval(0.0)};
    out->J_col[i] = Multiply(R, zs);
    out->z[i] = {R[0][2], R[1][2], R[2][2]};
    if (i + 1 < kNumJoints) R = Multiply(R, joints[i].R);
  }
}

}  // namespace lyapac::certify
