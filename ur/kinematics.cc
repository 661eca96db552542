#include "ur/kinematics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "ur/calibration.h"

namespace lyapac::ur {

Ur10Data::Ur10Data(const UrModel& model) {
  for (int i = 0; i < kNumJoints; ++i) {
    cos_alpha[i] = std::cos(model.dh[i].alpha_rad);
    sin_alpha[i] = std::sin(model.dh[i].alpha_rad);
  }
  for (auto& R : R_Bi) R.setIdentity();
  for (auto& p : p_Bi) p.setZero();
  for (int i = 0; i < kNumJoints; ++i) {
    R_origin[i].setIdentity();
    p_origin[i].setZero();
    if (model.calibration) {
      R_origin[i] = RotationFromRpy(model.calibration->joints[i].rpy_rad);
      p_origin[i] = model.calibration->joints[i].xyz_m;
    }
  }
}

namespace {
// The TCP from the flange frame (R_Bi[6], p_Bi[6]) and the tool transform.
void ApplyTool(const UrModel& model, Ur10Data* data) {
  Ur10Data& d = *data;
  const Matrix3d& R6 = d.R_Bi[kNumJoints];
  d.R_BE.noalias() = R6 * model.T_flange_tool.topLeftCorner<3, 3>();
  d.p_BE.noalias() = R6 * model.T_flange_tool.topRightCorner<3, 1>();
  d.p_BE += d.p_Bi[kNumJoints];
}

// The calibrated chain base · Π (O_i Rz(q_i)): frame i is joint i+1's origin frame, frame 6 the
// last link (the flange).
void CalibratedForwardKinematics(const UrModel& model, const Eigen::Ref<const Vector6d>& q,
                                 Ur10Data* data) {
  Ur10Data& d = *data;
  const Matrix4d T0 = model.BaseTransform();
  Matrix3d R_link = T0.topLeftCorner<3, 3>();
  Vector3d p_link = T0.topRightCorner<3, 1>();
  for (int i = 0; i < kNumJoints; ++i) {
    d.p_Bi[i].noalias() = R_link * d.p_origin[i];
    d.p_Bi[i] += p_link;
    d.R_Bi[i].noalias() = R_link * d.R_origin[i];
    // Link i+1 = origin frame · Rz(q_i).
    const double c = std::cos(q[i]);
    const double s = std::sin(q[i]);
    const Matrix3d& Ra = d.R_Bi[i];
    R_link.col(0) = c * Ra.col(0) + s * Ra.col(1);
    R_link.col(1) = c * Ra.col(1) - s * Ra.col(0);
    R_link.col(2) = Ra.col(2);
    p_link = d.p_Bi[i];
  }
  d.R_Bi[kNumJoints] = R_link;
  d.p_Bi[kNumJoints] = p_link;
  ApplyTool(model, data);
}
}  // namespace

void ComputeForwardKinematics(const UrModel& model, const Eigen::Ref<const Vector6d>& q,
                              Ur10Data* data) {
  if (model.calibration) {
    CalibratedForwardKinematics(model, q, data);
    return;
  }
  Ur10Data& d = *data;
  const Matrix4d T0 = model.BaseTransform();
  d.R_Bi[0] = T0.topLeftCorner<3, 3>();
  d.p_Bi[0] = T0.topRightCorner<3, 1>();
  for (int i = 0; i < kNumJoints; ++i) {
    const DhJoint& j = model.dh[i];
    const double theta = q[i] + j.theta_offset_rad;
    const double ct = std::cos(theta);
    const double st = std::sin(theta);
    const double ca = d.cos_alpha[i];
    const double sa = d.sin_alpha[i];
    // Standard DH: Rz(θ) Tz(d) Tx(a) Rx(α).
    Matrix3d Ri;
    Ri << ct, -st * ca, st * sa,  //
        st, ct * ca, -ct * sa,    //
        0.0, sa, ca;
    const Vector3d pi(j.a_m * ct, j.a_m * st, j.d_m);
    d.p_Bi[i + 1].noalias() = d.R_Bi[i] * pi;
    d.p_Bi[i + 1] += d.p_Bi[i];
    d.R_Bi[i + 1].noalias() = d.R_Bi[i] * Ri;
  }
  ApplyTool(model, data);
}

void ComputeKinematics(const UrModel& model, const Eigen::Ref<const Vector6d>& q, Ur10Data* data) {
  ComputeForwardKinematics(model, q, data);
  Ur10Data& d = *data;
  for (int i = 0; i < kNumJoints; ++i) {
    const Vector3d z = d.R_Bi[i].col(2);
    const Vector3d r = d.p_BE - d.p_Bi[i];
    const Vector3d v = z.cross(r);
    d.J_geometric.block<3, 1>(0, i) = v;
    d.J_geometric.block<3, 1>(3, i) = z;
  }
  d.J_position = d.J_geometric.topRows<3>();
}

Matrix4d TcpTransform(const Ur10Data& data) {
  Matrix4d T = Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = data.R_BE;
  T.topRightCorner<3, 1>() = data.p_BE;
  return T;
}

namespace {
// a + b rounded toward +∞ (the round-to-nearest sum moved up by one ulp).
double AddUp(double a, double b) {
  return std::nextafter(a + b, std::numeric_limits<double>::infinity());
}

// An upper bound of ‖v‖: the computed norm has a relative error below 3ε (three rounded
// squares, two sums, one square root), so scaling by 1 + 4ε and rounding up covers it.
double NormUp(const Vector3d& v) {
  const double n = v.norm();
  return std::nextafter(n * (1.0 + 4.0 * std::numeric_limits<double>::epsilon()),
                        std::numeric_limits<double>::infinity());
}
}  // namespace

namespace {
// L[j] ≥ max over q of ‖p − o_j‖ (the tool position's distance from joint j's axis origin):
// the reach beyond joint j, from the DH table or the calibrated chain, rounded up.
std::array<double, kNumJoints> ReachBeyondJoints(const UrModel& model) {
  std::array<double, kNumJoints> L{};
  double tail = NormUp(model.T_flange_tool.topRightCorner<3, 1>());
  if (model.calibration) {
    // ‖p − o_j‖ ≤ Σ_{i>j} ‖xyz_i‖ + ‖tool‖, o_j the origin of joint j's origin frame.
    for (int j = kNumJoints - 1; j >= 0; --j) {
      L[j] = tail;
      tail = AddUp(tail, NormUp(model.calibration->joints[j].xyz_m));
    }
  } else {
    for (int j = kNumJoints - 1; j >= 0; --j) {
      tail = AddUp(tail, AddUp(std::abs(model.dh[j].a_m), std::abs(model.dh[j].d_m)));
      L[j] = tail;
    }
  }
  return L;
}
}  // namespace

double FkSecondDerivativeBound(const UrModel& model) {
  const std::array<double, kNumJoints> L = ReachBeyondJoints(model);
  double H = 0.0;
  for (int i = 0; i < kNumJoints; ++i) {
    double row = 0.0;
    for (int j = 0; j < kNumJoints; ++j) row = AddUp(row, L[std::max(i, j)]);
    H = std::max(H, row);
  }
  return H;
}

double PositionJacobianBound(const UrModel& model) {
  // ‖J‖₂ ≤ ‖J‖_F and column i is z_i × (p − o_i), of norm ≤ ‖p − o_i‖ ≤ L[i].
  const std::array<double, kNumJoints> L = ReachBeyondJoints(model);
  double sum = 0.0;
  for (const double l : L) sum = AddUp(sum, std::nextafter(l * l, INFINITY));
  return std::nextafter(std::sqrt(sum), INFINITY);
}

}  // namespace lyapac::ur
