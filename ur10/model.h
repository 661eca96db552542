#pragma once
/// UR10 (CB3) and UR10e kinematic models as data: standard DH parameters, joint limits and
/// base/tool frames. Immutable once built; per-step results live in Ur10Data (kinematics.h).

#include <array>
#include <string>
#include <string_view>

#include "ur10/types.h"

namespace lyapac::ur10 {

/// Which arm.
enum class ModelType { kUr10, kUr10e };
/// "ur10" or "ur10e".
std::string_view ToString(ModelType type);
/// Parses "ur10" / "ur10e"; throws std::invalid_argument naming the value otherwise.
ModelType ModelTypeFromString(std::string_view name);

/// Base frame in which positions are expressed.
/// kBase: the UR controller's base frame (the DH base; what RTDE actual_TCP_pose uses).
/// kBaseLink: ROS base_link, rotated by π about z from kBase (x and y negated).
enum class BaseFrame { kBase, kBaseLink };
/// "base" or "base_link".
std::string_view ToString(BaseFrame frame);
/// Parses "base" / "base_link"; throws std::invalid_argument otherwise.
BaseFrame BaseFrameFromString(std::string_view name);

/// Standard DH parameters of one joint: T_i = Rz(θ_i + offset_i) Tz(d_i) Tx(a_i) Rx(α_i).
struct DhJoint {
  double a_m = 0.0;
  double d_m = 0.0;
  double alpha_rad = 0.0;
  double theta_offset_rad = 0.0;
};

/// An arm: DH table, limits, frames. Units: metres, radians, seconds.
struct Ur10Model {
  ModelType type = ModelType::kUr10;
  std::array<DhJoint, kNumJoints> dh{};
  Vector6d q_min_rad = Vector6d::Constant(-2.0 * 3.14159265358979323846);
  Vector6d q_max_rad = Vector6d::Constant(2.0 * 3.14159265358979323846);
  Vector6d qd_max_rad_s = Vector6d::Zero();  ///< symmetric joint speed limits
  BaseFrame frame = BaseFrame::kBase;
  /// Flange-to-tool transform (identity: the TCP is the flange).
  Matrix4d T_flange_tool = Matrix4d::Identity();

  /// Rigid transform from the DH base frame to the selected reporting frame.
  Matrix4d BaseTransform() const;
  /// Checks limits and frames; on failure writes the reason to *why and returns false.
  bool IsValid(std::string* why) const;
};

/// The nominal UR10 (CB3) model (DH from UR / ur_description; limits from joint_limits.yaml).
Ur10Model MakeUr10(BaseFrame frame = BaseFrame::kBase);
/// The nominal UR10e model.
Ur10Model MakeUr10e(BaseFrame frame = BaseFrame::kBase);
/// MakeUr10 or MakeUr10e by type.
Ur10Model MakeModel(ModelType type, BaseFrame frame = BaseFrame::kBase);

}  // namespace lyapac::ur10
