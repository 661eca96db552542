#include "ur10/model.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace lyapac::ur10 {

namespace {
constexpr double kPi = std::numbers::pi;
// 120 deg/s for base and shoulder, 180 deg/s for elbow and wrists (ur-interface.md §5.3).
Vector6d UrSpeedLimits() {
  Vector6d v;
  v << 2.0 * kPi / 3.0, 2.0 * kPi / 3.0, kPi, kPi, kPi, kPi;
  return v;
}
}  // namespace

std::string_view ToString(ModelType type) {
  switch (type) {
    case ModelType::kUr10:
      return "ur10";
    case ModelType::kUr10e:
      return "ur10e";
  }
  return "unknown";
}

ModelType ModelTypeFromString(std::string_view name) {
  if (name == "ur10") return ModelType::kUr10;
  if (name == "ur10e") return ModelType::kUr10e;
  throw std::invalid_argument("robot.model: expected 'ur10' or 'ur10e', got '" + std::string(name) +
                              "'");
}

std::string_view ToString(BaseFrame frame) {
  switch (frame) {
    case BaseFrame::kBase:
      return "base";
    case BaseFrame::kBaseLink:
      return "base_link";
  }
  return "unknown";
}

BaseFrame BaseFrameFromString(std::string_view name) {
  if (name == "base") return BaseFrame::kBase;
  if (name == "base_link") return BaseFrame::kBaseLink;
  throw std::invalid_argument("robot.frame: expected 'base' or 'base_link', got '" +
                              std::string(name) + "'");
}

Matrix4d Ur10Model::BaseTransform() const {
  Matrix4d T = Matrix4d::Identity();
  if (frame == BaseFrame::kBaseLink) {
    // Rz(π): base_link = Rz(π) · base (ur_description base_link-base_fixed_joint, rpy 0 0 π).
    T(0, 0) = -1.0;
    T(1, 1) = -1.0;
  }
  return T;
}

bool Ur10Model::IsValid(std::string* why) const {
  auto fail = [why](std::string msg) {
    if (why) *why = std::move(msg);
    return false;
  };
  for (int i = 0; i < kNumJoints; ++i) {
    const DhJoint& j = dh[i];
    if (!std::isfinite(j.a_m) || !std::isfinite(j.d_m) || !std::isfinite(j.alpha_rad) ||
        !std::isfinite(j.theta_offset_rad)) {
      return fail("robot.dh[" + std::to_string(i) + "]: expected finite values");
    }
    if (!(q_min_rad[i] < q_max_rad[i])) {
      return fail("robot.q_min/q_max[" + std::to_string(i) + "]: expected q_min < q_max");
    }
    if (!(qd_max_rad_s[i] > 0.0) || !std::isfinite(qd_max_rad_s[i])) {
      return fail("robot.qd_max[" + std::to_string(i) + "]: expected a finite value > 0, got " +
                  std::to_string(qd_max_rad_s[i]));
    }
  }
  if (!T_flange_tool.allFinite()) return fail("robot.tool: expected a finite transform");
  const Matrix3d R = T_flange_tool.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Matrix3d::Identity()).norm() > 1e-9 || R.determinant() < 0.0) {
    return fail("robot.tool: expected a rotation matrix in the flange-to-tool transform");
  }
  return true;
}

Ur10Model MakeUr10(BaseFrame frame) {
  Ur10Model m;
  m.type = ModelType::kUr10;
  // a, d, alpha (ur-interface.md §5.1; UR's published DH table, ur_description).
  m.dh = {{{0.0, 0.1273, kPi / 2, 0.0},
           {-0.612, 0.0, 0.0, 0.0},
           {-0.5723, 0.0, 0.0, 0.0},
           {0.0, 0.163941, kPi / 2, 0.0},
           {0.0, 0.1157, -kPi / 2, 0.0},
           {0.0, 0.0922, 0.0, 0.0}}};
  m.qd_max_rad_s = UrSpeedLimits();
  m.frame = frame;
  return m;
}

Ur10Model MakeUr10e(BaseFrame frame) {
  Ur10Model m;
  m.type = ModelType::kUr10e;
  m.dh = {{{0.0, 0.1807, kPi / 2, 0.0},
           {-0.6127, 0.0, 0.0, 0.0},
           {-0.57155, 0.0, 0.0, 0.0},
           {0.0, 0.17415, kPi / 2, 0.0},
           {0.0, 0.11985, -kPi / 2, 0.0},
           {0.0, 0.11655, 0.0, 0.0}}};
  m.qd_max_rad_s = UrSpeedLimits();
  m.frame = frame;
  return m;
}

Ur10Model MakeModel(ModelType type, BaseFrame frame) {
  return type == ModelType::kUr10 ? MakeUr10(frame) : MakeUr10e(frame);
}

}  // namespace lyapac::ur10
