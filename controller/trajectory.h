#pragma once
/// Task-space reference trajectories x_d(t) (eq. 2). G(k) = x_d((k+1)T) − x_d(kT) is taken as
/// an exact difference of the curve, never a derivative.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/enum_names.h"
#include "ur/types.h"

namespace lyapac::controller {

enum class TrajectoryType { kEllipse, kCircle, kLine, kCsv };
/// The names of TrajectoryType values (common/enum_names.h).
inline constexpr common::EnumName<TrajectoryType> kTrajectoryTypeNames[] = {
    {TrajectoryType::kEllipse, "ellipse"},
    {TrajectoryType::kCircle, "circle"},
    {TrajectoryType::kLine, "line"},
    {TrajectoryType::kCsv, "csv"},
};
std::string_view ToString(TrajectoryType t);
TrajectoryType TrajectoryTypeFromString(std::string_view name);

/// Parameters of every reference type (only the fields of `type` are used). Metres, radians,
/// seconds; positions in the scenario's base frame.
struct TrajectoryOptions {
  TrajectoryType type = TrajectoryType::kEllipse;
  // Ellipse: x_d(t) = c + a_sin sin(ωt + φ) + a_cos cos(ωt + φ).
  // The paper's default reading (docs/design.md "Scenarios from the paper"): c = [0, 0, 1.0075],
  // a_sin = [0.3, 0, 0], a_cos = [0, −0.3, −0.2575], ω = 0.2 rad/s: starts at [0, −0.3, 0.75].
  Vector3d center_m{0.0, 0.0, 1.0075};
  Vector3d axis_sin_m{0.3, 0.0, 0.0};
  Vector3d axis_cos_m{0.0, -0.3, -0.2575};
  double angular_speed_rad_s = 0.2;
  double phase_rad = 0.0;
  // Circle: x_d(t) = c + r (cos(ωt + φ) u + sin(ωt + φ) v), u, v ⊥ normal (center_m, ω, φ shared).
  double radius_m = 0.3;
  Vector3d normal{0.0, 0.0, 1.0};
  // Line: from start to end in duration, then held at end.
  Vector3d start_m{0.0, -0.3, 0.75};
  Vector3d end_m{0.0, 0.3, 0.75};
  double line_duration_s = 5.0;
  // CSV: rows "t,x,y,z" (header allowed), strictly increasing t; linear interpolation, held
  // constant outside [t_first, t_last].
  std::string csv_path;

  /// Checks the fields of `type`; writes "reference.<field>: expected …, got …" to *why.
  bool IsValid(std::string* why) const;
};

/// A reference curve.
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  /// x_d(t) [m].
  virtual Vector3d Position(double t) const = 0;
};

/// Builds the trajectory; throws std::invalid_argument naming the field on bad options or an
/// unreadable/malformed CSV file.
std::unique_ptr<Trajectory> MakeTrajectory(const TrajectoryOptions& options);

/// A CSV reference from parsed samples (times strictly increasing, ≥ 2 rows).
std::unique_ptr<Trajectory> MakeSampledTrajectory(std::vector<double> t, std::vector<Vector3d> x);

}  // namespace lyapac::controller
