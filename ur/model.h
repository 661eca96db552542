#pragma once
/// The Universal Robots arm family as data: standard DH parameters, joint limits, base/tool frames
/// and an optional factory calibration. Immutable once built; per-step results live in Ur10Data
/// (kinematics.h). (The names still say "Ur10": the type now describes every UR arm.)

#include <array>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "common/enum_names.h"
#include "ur/types.h"

namespace lyapac::ur {

/// Which arm. CB3: kUr3, kUr5, kUr10; e-Series: kUr3e, kUr5e, kUr10e, kUr16e; UR20 and UR30
/// (e-Series controller, 5.14+). kUr10 and kUr10e keep their original positions.
enum class ModelType { kUr10, kUr10e, kUr3, kUr5, kUr3e, kUr5e, kUr16e, kUr20, kUr30 };
/// Every model, CB3 first then e-Series by payload.
std::span<const ModelType> AllModelTypes();
/// "ur3", "ur5", "ur10", "ur3e", "ur5e", "ur10e", "ur16e", "ur20" or "ur30".
std::string_view ToString(ModelType type);
/// Parses a model name; throws std::invalid_argument naming the value and listing the valid
/// names otherwise.
ModelType ModelTypeFromString(std::string_view name);
/// The valid model names, comma separated (for help texts and error messages).
std::string ModelNamesList();
/// True for the e-Series controllers (UR3e ... UR16e, UR20, UR30), false for CB3.
bool IsESeries(ModelType type);
/// The controller's RTDE/servo rate [Hz]: 125 for CB3, 500 for e-Series.
double ControllerRateHz(ModelType type);

/// Base frame in which positions are expressed.
/// kBase: the UR controller's base frame (the DH base; what RTDE actual_TCP_pose uses).
/// kBaseLink: ROS base_link, rotated by π about z from kBase (x and y negated).
enum class BaseFrame { kBase, kBaseLink };
/// The names of BaseFrame values (common/enum_names.h).
inline constexpr common::EnumName<BaseFrame> kBaseFrameNames[] = {
    {BaseFrame::kBase, "base"},
    {BaseFrame::kBaseLink, "base_link"},
};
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

/// One joint's origin in its parent link's frame, as a URDF `<origin xyz rpy>`: the joint rotates
/// about the z axis of parent · Tr(xyz) · R(rpy), R(rpy) = Rz(yaw) Ry(pitch) Rx(roll).
struct JointOrigin {
  Vector3d xyz_m = Vector3d::Zero();
  Vector3d rpy_rad = Vector3d::Zero();  ///< roll, pitch, yaw
};

/// A factory calibration in the ROS ur_description form (kinematics YAML): the origins of
/// shoulder, upper_arm, forearm, wrist_1, wrist_2, wrist_3. The chain is the UR base frame
/// (ur_description base_link_inertia), then O_i Rz(q_i) for i = 1..6; it ends in the flange
/// (tool0 = DH frame 6). See ur/calibration.h.
struct Calibration {
  std::array<JointOrigin, kNumJoints> joints{};
  std::string hash;    ///< the file's `hash` (e.g. "calib_12788084448423163542"), may be empty
  std::string source;  ///< where it was read from (file path), for reports

  /// Checks every value is finite, every length |x| <= 2 m and every angle |a| <= 2π (a file in
  /// millimetres or degrees fails); on failure writes the field (e.g.
  /// "kinematics.forearm.x: ...") to *why and returns false.
  bool IsValid(std::string* why) const;
};

/// An arm: DH table, limits, frames, calibration. Units: metres, radians, seconds.
struct UrModel {
  ModelType type = ModelType::kUr10;
  /// The nominal DH table. When `calibration` is set, kinematics use the calibrated chain and
  /// this table stays the nominal one the calibration refines.
  std::array<DhJoint, kNumJoints> dh{};
  Vector6d q_min_rad = Vector6d::Constant(-2.0 * 3.14159265358979323846);
  Vector6d q_max_rad = Vector6d::Constant(2.0 * 3.14159265358979323846);
  Vector6d qd_max_rad_s = Vector6d::Zero();  ///< symmetric joint speed limits
  BaseFrame frame = BaseFrame::kBase;
  /// Flange-to-tool transform (identity: the TCP is the flange).
  Matrix4d T_flange_tool = Matrix4d::Identity();
  /// The factory calibration (ur/calibration.h ApplyCalibration), shared and immutable; null:
  /// the nominal DH table.
  std::shared_ptr<const Calibration> calibration;

  /// Rigid transform from the DH base frame to the selected reporting frame.
  Matrix4d BaseTransform() const;
  /// True when kinematics use a calibrated chain instead of `dh`. Code that reads `dh` directly
  /// (interval kinematics, certificates) must refuse such a model.
  bool is_calibrated() const { return calibration != nullptr; }
  /// Checks limits, frames and the calibration's values; on failure writes the reason (field
  /// named) to *why and returns false.
  bool IsValid(std::string* why) const;
};

/// The nominal model of `type` (DH from UR's published table, joint ranges and speeds from the
/// user manual; sources in model.cc).
UrModel MakeModel(ModelType type, BaseFrame frame = BaseFrame::kBase);
/// MakeModel(ModelTypeFromString(name), frame); throws std::invalid_argument listing the valid
/// names for an unknown one.
UrModel ModelByName(std::string_view name, BaseFrame frame = BaseFrame::kBase);
/// The nominal UR10 (CB3) model.
UrModel MakeUr10(BaseFrame frame = BaseFrame::kBase);
/// The nominal UR10e model.
UrModel MakeUr10e(BaseFrame frame = BaseFrame::kBase);

/// The name before the UR family landed; kept for one release.
using Ur10Model [[deprecated("lyapac::ur::UrModel")]] = UrModel;

}  // namespace lyapac::ur

namespace lyapac {
/// The namespace before the UR family landed (`lyapac::ur10`); kept for one release.
namespace ur10 = ur;
}  // namespace lyapac
