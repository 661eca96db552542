#include "controller/trajectory.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace lyapac::controller {

namespace {

std::string Vec(const Vector3d& v) {
  std::ostringstream os;
  os << "[" << v[0] << ", " << v[1] << ", " << v[2] << "]";
  return os.str();
}

class EllipseTrajectory final : public Trajectory {
 public:
  explicit EllipseTrajectory(const TrajectoryOptions& o) : o_(o) {}
  Vector3d Position(double t) const override {
    const double a = o_.angular_speed_rad_s * t + o_.phase_rad;
    return o_.center_m + std::sin(a) * o_.axis_sin_m + std::cos(a) * o_.axis_cos_m;
  }

 private:
  TrajectoryOptions o_;
};

class CircleTrajectory final : public Trajectory {
 public:
  explicit CircleTrajectory(const TrajectoryOptions& o) : o_(o) {
    const Vector3d n = o.normal.normalized();
    // u: the unit axis least aligned with n, projected onto the plane.
    Vector3d seed = Vector3d::UnitX();
    if (std::abs(n.x()) > 0.9) seed = Vector3d::UnitY();
    u_ = (seed - n.dot(seed) * n).normalized();
    v_ = n.cross(u_);
  }
  Vector3d Position(double t) const override {
    const double a = o_.angular_speed_rad_s * t + o_.phase_rad;
    return o_.center_m + o_.radius_m * (std::cos(a) * u_ + std::sin(a) * v_);
  }

 private:
  TrajectoryOptions o_;
  Vector3d u_, v_;
};

class LineTrajectory final : public Trajectory {
 public:
  explicit LineTrajectory(const TrajectoryOptions& o) : o_(o) {}
  Vector3d Position(double t) const override {
    const double s = std::clamp(t / o_.line_duration_s, 0.0, 1.0);
    return o_.start_m + s * (o_.end_m - o_.start_m);
  }

 private:
  TrajectoryOptions o_;
};

class SampledTrajectory final : public Trajectory {
 public:
  SampledTrajectory(std::vector<double> t, std::vector<Vector3d> x)
      : t_(std::move(t)), x_(std::move(x)) {}
  Vector3d Position(double t) const override {
    if (t <= t_.front()) return x_.front();
    if (t >= t_.back()) return x_.back();
    const auto it = std::upper_bound(t_.begin(), t_.end(), t);
    const size_t i = static_cast<size_t>(it - t_.begin());
    const double w = (t - t_[i - 1]) / (t_[i] - t_[i - 1]);
    return (1.0 - w) * x_[i - 1] + w * x_[i];
  }

 private:
  std::vector<double> t_;
  std::vector<Vector3d> x_;
};

}  // namespace

std::string_view ToString(TrajectoryType v) {
  return common::NameOf<TrajectoryType>(kTrajectoryTypeNames, v);
}

TrajectoryType TrajectoryTypeFromString(std::string_view name) {
  return common::ValueOf<TrajectoryType>(kTrajectoryTypeNames, name, "reference.type");
}

bool TrajectoryOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (!center_m.allFinite())
    return fail("reference.center_m: expected finite values, got " + Vec(center_m));
  if (!std::isfinite(angular_speed_rad_s))
    return fail("reference.angular_speed_rad_s: expected a finite value");
  if (!std::isfinite(phase_rad)) return fail("reference.phase_rad: expected a finite value");
  switch (type) {
    case TrajectoryType::kEllipse:
      if (!axis_sin_m.allFinite())
        return fail("reference.axis_sin_m: expected finite values, got " + Vec(axis_sin_m));
      if (!axis_cos_m.allFinite())
        return fail("reference.axis_cos_m: expected finite values, got " + Vec(axis_cos_m));
      break;
    case TrajectoryType::kCircle:
      if (!(radius_m > 0.0) || !std::isfinite(radius_m)) {
        return fail("reference.radius_m: expected a finite value > 0, got " +
                    std::to_string(radius_m));
      }
      if (!normal.allFinite() || normal.norm() < 1e-12) {
        return fail("reference.normal: expected a finite non-zero vector, got " + Vec(normal));
      }
      break;
    case TrajectoryType::kLine:
      if (!start_m.allFinite())
        return fail("reference.start_m: expected finite values, got " + Vec(start_m));
      if (!end_m.allFinite())
        return fail("reference.end_m: expected finite values, got " + Vec(end_m));
      if (!(line_duration_s > 0.0) || !std::isfinite(line_duration_s)) {
        return fail("reference.line_duration_s: expected a finite value > 0, got " +
                    std::to_string(line_duration_s));
      }
      break;
    case TrajectoryType::kCsv:
      if (csv_path.empty()) return fail("reference.csv_path: expected a file path, got ''");
      break;
  }
  return true;
}

std::unique_ptr<Trajectory> MakeSampledTrajectory(std::vector<double> t, std::vector<Vector3d> x) {
  if (t.size() < 2 || t.size() != x.size()) {
    throw std::invalid_argument("reference.csv_path: expected at least 2 samples, got " +
                                std::to_string(t.size()));
  }
  for (size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]) || !x[i].allFinite()) {
      throw std::invalid_argument("reference.csv_path: sample " + std::to_string(i) +
                                  ": expected finite values");
    }
    if (i > 0 && !(t[i] > t[i - 1])) {
      throw std::invalid_argument("reference.csv_path: sample " + std::to_string(i) +
                                  ": expected strictly increasing time, got " +
                                  std::to_string(t[i]) + " after " + std::to_string(t[i - 1]));
    }
  }
  return std::make_unique<SampledTrajectory>(std::move(t), std::move(x));
}

namespace {
std::unique_ptr<Trajectory> LoadCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("reference.csv_path: cannot read '" + path + "'");
  std::vector<double> t;
  std::vector<Vector3d> x;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream is(line);
    double v[4];
    int n = 0;
    std::string tok;
    bool numeric = true;
    while (is >> tok && n < 5) {
      char* end = nullptr;
      const double d = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0') {
        numeric = false;
        break;
      }
      if (n < 4) v[n] = d;
      ++n;
    }
    if (!numeric) {
      if (t.empty() && x.empty() && line_no == 1) continue;  // header
      throw std::invalid_argument("reference.csv_path: " + path + ":" + std::to_string(line_no) +
                                  ": expected numbers t,x,y,z, got '" + line + "'");
    }
    if (n != 4) {
      throw std::invalid_argument("reference.csv_path: " + path + ":" + std::to_string(line_no) +
                                  ": expected 4 columns t,x,y,z, got " + std::to_string(n));
    }
    t.push_back(v[0]);
    x.emplace_back(v[1], v[2], v[3]);
  }
  return MakeSampledTrajectory(std::move(t), std::move(x));
}
}  // namespace

std::unique_ptr<Trajectory> MakeTrajectory(const TrajectoryOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  switch (options.type) {
    case TrajectoryType::kEllipse:
      return std::make_unique<EllipseTrajectory>(options);
    case TrajectoryType::kCircle:
      return std::make_unique<CircleTrajectory>(options);
    case TrajectoryType::kLine:
      return std::make_unique<LineTrajectory>(options);
    case TrajectoryType::kCsv:
      return LoadCsv(options.csv_path);
  }
  throw std::invalid_argument("reference.type: unknown");
}

}  // namespace lyapac::controller
