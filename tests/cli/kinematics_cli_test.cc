// `lyapac fk` / `lyapac jacobian` for every arm model and with a calibration file, end to end:
// the printed JSON (full double precision) against orocos-kdl built from the same table or the
// same calibrated chain, and the errors for unknown models and bad files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "kdl_reference/kdl_chain.h"
#include "scenarios/calibration_file.h"
#include "ur/calibration.h"
#include "ur/model.h"

namespace lyapac {
namespace {

namespace fs = std::filesystem;

struct Result {
  int status;
  std::string out;
};

Result RunCli(const std::string& args, bool with_stderr = false) {
  const std::string cmd =
      std::string(LYAPAC_CLI_PATH) + " " + args + (with_stderr ? " 2>&1" : " 2>/dev/null");
  Result r{0, ""};
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

const char* kQ = "0.1 -1.2 1.3 -1.6 -1.57 0.3";

KDL::JntArray KdlQ() {
  KDL::JntArray q(6);
  const double v[6] = {0.1, -1.2, 1.3, -1.6, -1.57, 0.3};
  for (int i = 0; i < 6; ++i) q(i) = v[i];
  return q;
}

// The CLI's fk and jacobian output for `args` against KDL from `model`: 1e-12, the library's
// agreement (ur_kinematics_test) survives printing because JSON keeps 17 digits.
void ExpectAgreesWithKdl(const std::string& args, const ur::UrModel& model) {
  const KDL::Chain chain = kdl_reference::MakeKdlChain(model);
  KDL::Frame f;
  ASSERT_GE(KDL::ChainFkSolverPos_recursive(chain).JntToCart(KdlQ(), f), 0);
  KDL::Jacobian jac(6);
  ASSERT_GE(KDL::ChainJntToJacSolver(chain).JntToJac(KdlQ(), jac), 0);

  const Result fk = RunCli("fk " + args + " -- " + kQ);
  ASSERT_EQ(fk.status, 0) << args;
  const auto j = nlohmann::json::parse(fk.out);
  EXPECT_EQ(j["model"], std::string(ur::ToString(model.type)));
  for (int r = 0; r < 3; ++r) {
    EXPECT_NEAR(j["position"][r].get<double>(), f.p(r), 1e-12) << args;
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(j["rotation"][r][c].get<double>(), f.M(r, c), 1e-12) << args;
    }
  }
  const Result jr = RunCli("jacobian " + args + " -- " + kQ);
  ASSERT_EQ(jr.status, 0) << args;
  const auto jj = nlohmann::json::parse(jr.out);
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) {
      EXPECT_NEAR(jj["geometric_jacobian"][r][c].get<double>(), jac.data(r, c), 1e-12) << args;
    }
  }
}

TEST(KinematicsCli, EveryModelAgreesWithKdl) {
  for (ur::ModelType t : ur::AllModelTypes()) {
    const std::string name(ur::ToString(t));
    ExpectAgreesWithKdl("--model " + name, ur::MakeModel(t));
    ExpectAgreesWithKdl("--model " + name + " --frame base_link",
                        ur::MakeModel(t, ur::BaseFrame::kBaseLink));
  }
}

TEST(KinematicsCli, CalibratedModelAgreesWithKdlFromTheCalibratedChain) {
  // A calibration 1-3 mm / 1-3 mrad off the nominal UR5e chain, written as a file.
  ur::Calibration c = ur::CalibrationFromDh(ur::MakeModel(ur::ModelType::kUr5e));
  for (int i = 0; i < 6; ++i) {
    c.joints[i].xyz_m += Vector3d(0.001, -0.002, 0.003) * (i % 2 ? 1.0 : -1.0);
    c.joints[i].rpy_rad += Vector3d(0.002, 0.001, -0.003) * (i % 3 ? 1.0 : -1.0);
  }
  c.hash = "calib_cli_test";
  const fs::path file = fs::temp_directory_path() /
                        ("lyapac_kinematics_cli_test_ur5e_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(file) << scenarios::CalibrationToYaml(c);
  const ur::UrModel model = ur::ApplyCalibration(ur::MakeModel(ur::ModelType::kUr5e),
                                                 scenarios::LoadCalibrationFile(file.string()));
  ExpectAgreesWithKdl("--model ur5e --calibration " + file.string(), model);
  const auto j = nlohmann::json::parse(
      RunCli("fk --model ur5e --calibration " + file.string() + " -- " + kQ).out);
  EXPECT_EQ(j["calibration"]["hash"], "calib_cli_test");
  EXPECT_EQ(j["calibration"]["file"], file.string());
  // The calibration matters: the nominal UR5e's TCP differs by millimetres.
  const auto n = nlohmann::json::parse(RunCli(std::string("fk --model ur5e -- ") + kQ).out);
  double d2 = 0.0;
  for (int r = 0; r < 3; ++r) {
    const double d = j["position"][r].get<double>() - n["position"][r].get<double>();
    d2 += d * d;
  }
  EXPECT_GT(std::sqrt(d2), 1e-3);
  fs::remove(file);
}

// lyapac ik: the pose that fk prints (its rotation as UR's rotation vector) gives eight branches,
// each reproducing the position to 1e-12 m, and with --seed the nearest branch is the seed
// itself (distance < 1e-9 rad). An unreachable pose has no valid branch; a non-finite entry and a
// wrong count exit 2 naming the field.
TEST(KinematicsCli, IkReturnsTheBranchesOfFksPose) {
  const Result fk = RunCli(std::string("fk --model ur10 -- ") + kQ);
  ASSERT_EQ(fk.status, 0) << fk.out;
  const auto f = nlohmann::json::parse(fk.out);
  Matrix3d R;
  for (int i = 0; i < 3; ++i) {
    for (int c = 0; c < 3; ++c) R(i, c) = f["rotation"][i][c].get<double>();
  }
  const Eigen::AngleAxisd aa(R);
  const Vector3d rv = aa.angle() * aa.axis();
  char pose[256];
  std::snprintf(pose, sizeof pose, "%.17g %.17g %.17g %.17g %.17g %.17g",
                f["position"][0].get<double>(), f["position"][1].get<double>(),
                f["position"][2].get<double>(), rv.x(), rv.y(), rv.z());
  const Result ik = RunCli(std::string("ik --model ur10 --seed ") + kQ + " -- " + pose);
  ASSERT_EQ(ik.status, 0) << ik.out;
  const auto j = nlohmann::json::parse(ik.out);
  EXPECT_EQ(j["count"], 8);
  for (const auto& b : j["branches"]) {
    ASSERT_TRUE(b["valid"].get<bool>()) << b.dump();
    EXPECT_LE(b["position_residual_m"].get<double>(), 1e-12) << b.dump();
  }
  EXPECT_LE(j["nearest"]["distance_rad"].get<double>(), 1e-9) << j.dump(2);
  const Result far = RunCli("ik --model ur10 -- 3 0 0 0 0 0");
  ASSERT_EQ(far.status, 0) << far.out;
  const auto jf = nlohmann::json::parse(far.out);
  EXPECT_EQ(jf["count"], 0);
  EXPECT_NE(jf["branches"][0]["note"].get<std::string>().find("unreachable"), std::string::npos);
  const Result nan = RunCli("ik --model ur10 -- 0.5 0 nan 0 0 0", true);
  EXPECT_EQ(nan.status, 2);
  EXPECT_NE(nan.out.find("pose.z"), std::string::npos) << nan.out;
  EXPECT_EQ(RunCli("ik --model ur10 -- 0.5 0 0.3", true).status, 2);
}

TEST(KinematicsCli, UnknownModelListsTheValidOnes) {
  const Result r = RunCli(std::string("fk --model ur7 -- ") + kQ, true);
  EXPECT_EQ(r.status, 2);
  for (const char* needle : {"robot.model", "'ur7'", "ur3", "ur5e", "ur16e", "ur30"}) {
    EXPECT_NE(r.out.find(needle), std::string::npos) << r.out;
  }
}

TEST(KinematicsCli, BadCalibrationFileIsRefusedWithTheFieldNamed) {
  const std::string data = std::string(LYAPAC_SOURCE_DIR) + "/tests/ur/data/";
  // A UR10 file on a UR5e.
  Result r = RunCli(
      "fk --model ur5e --calibration " + data + "ur10_default_kinematics.yaml -- " + kQ, true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("another model"), std::string::npos) << r.out;
  // An angle in degrees.
  const fs::path file = fs::temp_directory_path() /
                        ("lyapac_kinematics_cli_test_bad_" + std::to_string(::getpid()) + ".yaml");
  std::ifstream in(data + "ur5e_default_kinematics.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t at = text.find("roll: 1.570796327");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 17, "roll: 90");
  std::ofstream(file) << text;
  r = RunCli("fk --model ur5e --calibration " + file.string() + " -- " + kQ, true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("kinematics.upper_arm.roll"), std::string::npos) << r.out;
  fs::remove(file);
}

}  // namespace
}  // namespace lyapac
