#include "ur/model.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace lyapac::ur {

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// One row of the family table: the six DH lengths that differ between models (a1 = a4 = a5 =
// a6 = 0, d2 = d3 = 0 and α = [π/2, 0, 0, π/2, −π/2, 0] for every UR arm), the joint speed
// limits [deg/s] and the model's name.
struct ModelSpec {
  ModelType type;
  std::string_view name;
  bool e_series;
  double d1, a2, a3, d4, d5, d6;  // [m]
  std::array<double, kNumJoints> speed_deg_s;
};

// DH lengths: UR's "DH parameters for calculations of kinematics and dynamics" article
// (universal-robots.com/articles/ur/application-installation/dh-parameters-for-calculations-of-
// kinematics-and-dynamics/), identical to ur_description's config/<model>/default_kinematics.yaml
// (Universal_Robots_ROS2_Description 2.4.5: shoulder.z = d1, forearm.x = a2, wrist_1.x = a3,
// wrist_1.z = d4, −wrist_2.y = d5, wrist_3.y = d6).
// Speeds: the user manuals' "joint ranges and speeds" as quoted in ur_description's
// config/<model>/joint_limits.yaml: UR3/CB3 v3.13 (99241), UR5/CB3 v3.13 (99202), UR10/CB3
// v3.13 (99203), UR3e/UR5e/UR10e/UR16e e-Series v5.8 (99403, 99404, 99405, 99473), UR20 v5.14
// (706-276-00; the UR30 file cites the same manual).
// Joint ranges: ±360° for every joint of every model (the manuals' working range; UR3/UR3e
// wrist 3 is continuous, "infinite", and lyapac keeps ±360° for it too, since certificate and
// solver boxes are built from these limits). ur_description's ±180° elbow is a ROS planning
// restriction, not the arm's.
// clang-format off
constexpr std::array<ModelSpec, 9> kFamily{{
    // type           name     e-Series d1     a2        a3        d4        d5       d6 [m]
    {ModelType::kUr3,   "ur3",   false, 0.1519,   -0.24365, -0.21325, 0.11235,  0.08535, 0.0819,
     {180, 180, 180, 360, 360, 360}},
    {ModelType::kUr5,   "ur5",   false, 0.089159, -0.425,   -0.39225, 0.10915,  0.09465, 0.0823,
     {180, 180, 180, 180, 180, 180}},
    {ModelType::kUr10,  "ur10",  false, 0.1273,   -0.612,   -0.5723,  0.163941, 0.1157,  0.0922,
     {120, 120, 180, 180, 180, 180}},
    {ModelType::kUr3e,  "ur3e",  true,  0.15185,  -0.24355, -0.2132,  0.13105,  0.08535, 0.0921,
     {180, 180, 180, 360, 360, 360}},
    {ModelType::kUr5e,  "ur5e",  true,  0.1625,   -0.425,   -0.3922,  0.1333,   0.0997,  0.0996,
     {180, 180, 180, 180, 180, 180}},
    {ModelType::kUr10e, "ur10e", true,  0.1807,   -0.6127,  -0.57155, 0.17415,  0.11985, 0.11655,
     {120, 120, 180, 180, 180, 180}},
    {ModelType::kUr16e, "ur16e", true,  0.1807,   -0.4784,  -0.36,    0.17415,  0.11985, 0.11655,
     {120, 120, 180, 180, 180, 180}},
    {ModelType::kUr20,  "ur20",  true,  0.2363,   -0.862,   -0.7287,  0.201,    0.1593,  0.1543,
     {120, 120, 150, 210, 210, 210}},
    {ModelType::kUr30,  "ur30",  true,  0.2363,   -0.637,   -0.5037,  0.201,    0.1593,  0.1543,
     {120, 120, 150, 210, 210, 210}},
}};
// clang-format on

constexpr std::array<ModelType, 9> kAllTypes{ModelType::kUr3,   ModelType::kUr5,  ModelType::kUr10,
                                             ModelType::kUr3e,  ModelType::kUr5e, ModelType::kUr10e,
                                             ModelType::kUr16e, ModelType::kUr20, ModelType::kUr30};

const ModelSpec& Spec(ModelType type) {
  for (const ModelSpec& s : kFamily) {
    if (s.type == type) return s;
  }
  throw std::invalid_argument("robot.model: unknown model type " +
                              std::to_string(static_cast<int>(type)));
}

bool IsRotation(const Matrix3d& R) {
  return (R.transpose() * R - Matrix3d::Identity()).norm() <= 1e-9 && R.determinant() > 0.0;
}

}  // namespace

bool Calibration::IsValid(std::string* why) const {
  const Calibration& c = *this;
  static constexpr std::array<std::string_view, kNumJoints> kJoint{
      "shoulder", "upper_arm", "forearm", "wrist_1", "wrist_2", "wrist_3"};
  static constexpr std::array<std::string_view, 3> kLen{"x", "y", "z"};
  static constexpr std::array<std::string_view, 3> kAng{"roll", "pitch", "yaw"};
  for (int i = 0; i < kNumJoints; ++i) {
    for (int k = 0; k < 3; ++k) {
      const double x = c.joints[i].xyz_m[k];
      const double a = c.joints[i].rpy_rad[k];
      const std::string base = "kinematics." + std::string(kJoint[i]) + ".";
      if (!std::isfinite(x) || std::abs(x) > 2.0) {
        if (why) {
          *why = base + std::string(kLen[k]) +
                 ": expected a finite length in metres with |x| <= 2 m, got " + std::to_string(x);
        }
        return false;
      }
      if (!std::isfinite(a) || std::abs(a) > 2.0 * kPi) {
        if (why) {
          *why = base + std::string(kAng[k]) +
                 ": expected a finite angle in radians with |angle| <= 2 pi, got " +
                 std::to_string(a);
        }
        return false;
      }
    }
  }
  return true;
}

std::span<const ModelType> AllModelTypes() { return kAllTypes; }

std::string_view ToString(ModelType type) {
  for (const ModelSpec& s : kFamily) {
    if (s.type == type) return s.name;
  }
  return "unknown";
}

std::string ModelNamesList() {
  std::string list;
  for (ModelType t : kAllTypes)
    list += std::string(list.empty() ? "" : ", ") + std::string(ToString(t));
  return list;
}

ModelType ModelTypeFromString(std::string_view name) {
  for (const ModelSpec& s : kFamily) {
    if (s.name == name) return s.type;
  }
  throw std::invalid_argument("robot.model: expected one of " + ModelNamesList() + ", got '" +
                              std::string(name) + "'");
}

bool IsESeries(ModelType type) { return Spec(type).e_series; }

double ControllerRateHz(ModelType type) { return IsESeries(type) ? 500.0 : 125.0; }

std::string_view ToString(BaseFrame v) { return common::NameOf<BaseFrame>(kBaseFrameNames, v); }

BaseFrame BaseFrameFromString(std::string_view name) {
  return common::ValueOf<BaseFrame>(kBaseFrameNames, name, "robot.frame");
}

Matrix4d UrModel::BaseTransform() const {
  Matrix4d T = Matrix4d::Identity();
  if (frame == BaseFrame::kBaseLink) {
    // Rz(π): base_link = Rz(π) · base (ur_description base_link-base_fixed_joint, rpy 0 0 π).
    T(0, 0) = -1.0;
    T(1, 1) = -1.0;
  }
  return T;
}

bool UrModel::IsValid(std::string* why) const {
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
  if (!IsRotation(T_flange_tool.topLeftCorner<3, 3>())) {
    return fail("robot.tool: expected a rotation matrix in the flange-to-tool transform");
  }
  std::string cal_why;
  if (calibration && !calibration->IsValid(&cal_why)) {
    return fail("robot.calibration (" + calibration->source + "): " + cal_why);
  }
  return true;
}

UrModel MakeModel(ModelType type, BaseFrame frame) {
  const ModelSpec& s = Spec(type);
  UrModel m;
  m.type = type;
  // a, d, α, θ offset.
  m.dh = {{{0.0, s.d1, kPi / 2, 0.0},
           {s.a2, 0.0, 0.0, 0.0},
           {s.a3, 0.0, 0.0, 0.0},
           {0.0, s.d4, kPi / 2, 0.0},
           {0.0, s.d5, -kPi / 2, 0.0},
           {0.0, s.d6, 0.0, 0.0}}};
  for (int i = 0; i < kNumJoints; ++i) m.qd_max_rad_s[i] = s.speed_deg_s[i] * kDeg;
  m.q_min_rad.setConstant(-2.0 * kPi);
  m.q_max_rad.setConstant(2.0 * kPi);
  m.frame = frame;
  return m;
}

UrModel ModelByName(std::string_view name, BaseFrame frame) {
  return MakeModel(ModelTypeFromString(name), frame);
}

UrModel MakeUr10(BaseFrame frame) { return MakeModel(ModelType::kUr10, frame); }

UrModel MakeUr10e(BaseFrame frame) { return MakeModel(ModelType::kUr10e, frame); }

}  // namespace lyapac::ur
