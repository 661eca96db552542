#include "controller/trained_correction.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace lyapac::controller {

bool TrainedCorrection::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(std::isfinite(gate_low_m) && std::isfinite(gate_high_m) && gate_low_m >= 0.0 &&
        gate_high_m > gate_low_m)) {
    return fail("weights.gate_m: expected 0 <= low < high, got [" + std::to_string(gate_low_m) +
                ", " + std::to_string(gate_high_m) + "]");
  }
  if (!std::isfinite(phase_rate_rad_s) || !std::isfinite(phase_offset_rad)) {
    return fail("weights.phase: expected finite rate and offset");
  }
  for (int i = 0; i < A.rows(); ++i) {
    for (int j = 0; j < A.cols(); ++j) {
      if (!std::isfinite(A(i, j))) {
        return fail("weights.A: expected finite entries, got " + std::to_string(A(i, j)) +
                    " at row " + std::to_string(i) + ", column " + std::to_string(j));
      }
    }
  }
  return true;
}

namespace {

std::string Num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string Vec(const Vector3d& v) {
  return "[" + Num(v[0]) + "," + Num(v[1]) + "," + Num(v[2]) + "]";
}

}  // namespace

std::string TrainingReference(const TrajectoryOptions& r) {
  const std::string type(ToString(r.type));
  switch (r.type) {
    case TrajectoryType::kEllipse:
      return type + " center=" + Vec(r.center_m) + " axis_sin=" + Vec(r.axis_sin_m) +
             " axis_cos=" + Vec(r.axis_cos_m) + " w=" + Num(r.angular_speed_rad_s) +
             " phase=" + Num(r.phase_rad);
    case TrajectoryType::kCircle:
      return type + " center=" + Vec(r.center_m) + " radius=" + Num(r.radius_m) +
             " normal=" + Vec(r.normal) + " w=" + Num(r.angular_speed_rad_s) +
             " phase=" + Num(r.phase_rad);
    case TrajectoryType::kLine:
      return type + " start=" + Vec(r.start_m) + " end=" + Vec(r.end_m) +
             " duration=" + Num(r.line_duration_s);
    case TrajectoryType::kCsv:
      break;
  }
  return type + " path=" + r.csv_path;
}

void CorrectionFeatures(const TrainedCorrection& c, const Vector3d& e, const Vector6d& q,
                        double t_s, CorrectionFeatureVector* phi) {
  Eigen::Matrix<double, 12, 1> s;
  for (int j = 0; j < 5; ++j) {
    s[j] = std::sin(q[j]);
    s[5 + j] = std::cos(q[j]);
  }
  const double phase = c.phase_rate_rad_s * t_s + c.phase_offset_rad;
  s[10] = std::sin(phase);
  s[11] = std::cos(phase);
  const double ne = e.norm();
  (*phi)[0] = 1.0;
  phi->segment<3>(1) = e;
  phi->segment<3>(4) = ne * e;
  phi->segment<12>(7) = s;
  for (int i = 0; i < 3; ++i) phi->segment<12>(19 + 12 * i) = e[i] * s;
}

double CorrectionGate(const TrainedCorrection& c, double error_norm_m) {
  const double g = (error_norm_m - c.gate_low_m) / (c.gate_high_m - c.gate_low_m);
  return std::clamp(g, 0.0, 1.0);
}

Vector6d EvaluateCorrection(const TrainedCorrection& c, const Vector3d& e, const Vector6d& q,
                            double t_s) {
  const double g = CorrectionGate(c, e.norm());
  if (g == 0.0) return Vector6d::Zero();
  CorrectionFeatureVector phi;
  CorrectionFeatures(c, e, q, t_s, &phi);
  return g * (c.A * phi);
}

}  // namespace lyapac::controller
