#include <Eigen/Geometry>
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "scenarios/calibration_file.h"
#include "ur/calibration.h"
#include "ur/ik.h"
#include "ur/kinematics.h"
#include "ur/model.h"

namespace lyapac::cli {

namespace {
struct KinArgs {
  std::string model = "ur10";
  std::string frame = "base";
  std::string calibration;  // kinematics YAML path, "" for the nominal DH table
  std::vector<double> q;
};

ur::UrModel ModelFrom(const KinArgs& a, Vector6d* q) {
  ur::UrModel m = ur::ModelByName(a.model, ur::BaseFrameFromString(a.frame));
  if (!a.calibration.empty()) {
    m = ur::ApplyCalibration(m, scenarios::LoadCalibrationFile(a.calibration));
  }
  if (a.q.size() != 6) {
    throw UsageError("q: expected 6 joint angles [rad], got " + std::to_string(a.q.size()) +
                     " (use -- before negative values)");
  }
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(a.q[i]))
      throw UsageError("q[" + std::to_string(i) + "]: expected a finite value");
    (*q)[i] = a.q[i];
  }
  return m;
}

template <typename M>
nlohmann::json Rows(const M& m) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    std::vector<double> row(static_cast<size_t>(m.cols()));
    for (Eigen::Index c = 0; c < m.cols(); ++c) row[static_cast<size_t>(c)] = m(i, c);
    j.push_back(row);
  }
  return j;
}

CLI::App* AddKinCommand(CLI::App& app, const char* name, const char* help,
                        std::shared_ptr<KinArgs> args) {
  CLI::App* c = app.add_subcommand(name, help);
  static const std::string model_help = "Arm model: " + ur::ModelNamesList();
  c->add_option("--model", args->model, model_help)->capture_default_str();
  c->add_option("--calibration", args->calibration,
                "Kinematics calibration YAML (ROS ur_description / ur_calibration format)");
  c->add_option("--frame", args->frame, "base (UR controller) | base_link (ROS)")
      ->capture_default_str();
  c->add_option("q", args->q, "Six joint angles [rad]")->expected(6)->required();
  return c;
}
}  // namespace

namespace {
// Adds one kinematics subcommand: parses the model and q, runs `fill` on fresh data, and prints
// the JSON it fills together with the frame and model names.
void AddKinJsonCommand(CLI::App& app, const char* name, const char* help,
                       void (*fill)(const ur::UrModel&, const Vector6d&, nlohmann::json*)) {
  auto args = std::make_shared<KinArgs>();
  AddKinCommand(app, name, help, args)->callback([args, fill] {
    Vector6d q;
    const ur::UrModel m = ModelFrom(*args, &q);
    nlohmann::json j;
    fill(m, q, &j);
    j["frame"] = std::string(ur::ToString(m.frame));
    j["model"] = std::string(ur::ToString(m.type));
    if (m.calibration) {
      j["calibration"] = {{"file", m.calibration->source}, {"hash", m.calibration->hash}};
    }
    std::cout << j.dump(2) << "\n";
  });
}
}  // namespace

namespace {
struct IkArgs {
  KinArgs kin;
  std::vector<double> pose;  ///< x y z [m], rx ry rz [rad] (UR's rotation vector)
  std::vector<double> seed;  ///< optional: shift to the nearest equivalents, name the nearest
};

// UR's pose p[x, y, z, rx, ry, rz] (the rotation vector: axis × angle) as a 4×4 transform.
Matrix4d PoseTransform(const std::vector<double>& p) {
  if (p.size() != 6) {
    throw UsageError("pose: expected x y z [m] rx ry rz [rad], got " + std::to_string(p.size()) +
                     " values (use -- before negative values)");
  }
  static const char* kNames[] = {"x", "y", "z", "rx", "ry", "rz"};
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(p[i])) throw UsageError(std::string("pose.") + kNames[i] + ": not finite");
  }
  const Vector3d r(p[3], p[4], p[5]);
  Matrix4d T = Matrix4d::Identity();
  const double angle = r.norm();
  if (angle > 0.0) T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle, r / angle).toRotationMatrix();
  T.topRightCorner<3, 1>() = Vector3d(p[0], p[1], p[2]);
  return T;
}

void RunIk(const IkArgs& a) {
  KinArgs kin = a.kin;
  kin.q.assign(6, 0.0);  // ModelFrom checks q; ik has none
  Vector6d unused;
  const ur::UrModel m = ModelFrom(kin, &unused);
  const Matrix4d T = PoseTransform(a.pose);
  ur::IkSolutions sol = ur::SolveIk(m, T);
  nlohmann::json j;
  if (!a.seed.empty()) {
    KinArgs seed_args = a.kin;
    seed_args.q = a.seed;
    Vector6d seed;
    ModelFrom(seed_args, &seed);
    ur::ShiftToSeed(m, seed, &sol);
    const ur::IkNearest n = ur::NearestBranch(m, T, seed);
    j["nearest"] = n.valid ? nlohmann::json{{"branch", std::string(ur::ToString(n.branch))},
                                            {"distance_rad", n.distance_rad}}
                           : nlohmann::json();
  }
  nlohmann::json branches = nlohmann::json::array();
  ur::Ur10Data d(m);
  for (int b = 0; b < ur::kNumIkBranches; ++b) {
    nlohmann::json e = {{"branch", std::string(ur::ToString(ur::BranchFromIndex(b)))},
                        {"valid", sol.valid[b]},
                        {"note", std::string(ur::ToString(sol.why[b]))}};
    if (sol.valid[b]) {
      e["q"] = std::vector<double>(sol.q[b].data(), sol.q[b].data() + 6);
      ur::ComputeForwardKinematics(m, sol.q[b], &d);
      e["position_residual_m"] = (d.p_BE - T.topRightCorner<3, 1>()).norm();
    } else {
      e["q"] = nullptr;
    }
    branches.push_back(e);
  }
  j["branches"] = branches;
  j["count"] = sol.count;
  j["frame"] = std::string(ur::ToString(m.frame));
  j["model"] = std::string(ur::ToString(m.type));
  std::cout << j.dump(2) << "\n";
}
}  // namespace

void RegisterKinematicsCommands(CLI::App& app) {
  auto ik = std::make_shared<IkArgs>();
  CLI::App* c = app.add_subcommand(
      "ik", "Closed-form inverse kinematics: the eight UR branches for a TCP pose (ur/ik.h)");
  static const std::string model_help = "Arm model: " + ur::ModelNamesList();
  c->add_option("--model", ik->kin.model, model_help)->capture_default_str();
  c->add_option("--calibration", ik->kin.calibration,
                "Kinematics calibration YAML (each branch refined on the calibrated FK)");
  c->add_option("--frame", ik->kin.frame, "base (UR controller) | base_link (ROS)")
      ->capture_default_str();
  c->add_option("--seed", ik->seed,
                "Six joint angles [rad]: each branch moved to the 2π-equivalent nearest them, "
                "and the nearest branch named")
      ->expected(6);
  c->add_option("pose", ik->pose, "TCP pose x y z [m] rx ry rz [rad] (UR's rotation vector)")
      ->expected(6)
      ->required();
  c->callback([ik] { RunIk(*ik); });

  AddKinJsonCommand(app, "fk", "Forward kinematics: TCP position [m] and rotation",
                    [](const ur::UrModel& m, const Vector6d& q, nlohmann::json* j) {
                      ur::Ur10Data d(m);
                      ur::ComputeForwardKinematics(m, q, &d);
                      (*j)["position"] = {d.p_BE.x(), d.p_BE.y(), d.p_BE.z()};
                      (*j)["rotation"] = Rows(d.R_BE);
                    });
  AddKinJsonCommand(app, "jacobian", "Position (3x6) and geometric (6x6) Jacobians",
                    [](const ur::UrModel& m, const Vector6d& q, nlohmann::json* j) {
                      ur::Ur10Data d(m);
                      ur::ComputeKinematics(m, q, &d);
                      (*j)["position_jacobian"] = Rows(d.J_position);
                      (*j)["geometric_jacobian"] = Rows(d.J_geometric);
                    });
}

}  // namespace lyapac::cli
