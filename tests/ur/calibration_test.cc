#include "ur/calibration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <limits>
#include <numbers>
#include <random>

#include "kdl_reference/kdl_chain.h"
#include "tests/ur/perturbed_calibration.h"
#include "tests/util/eigen_compare.h"
#include "ur/kinematics.h"

namespace lyapac::ur {
namespace {

using lyapac::testing::MatricesNear;
constexpr double kPi = std::numbers::pi;

Vector6d RandomQ(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-2 * kPi, 2 * kPi);
  Vector6d q;
  for (int i = 0; i < 6; ++i) q[i] = u(rng);
  return q;
}

using testing::PerturbedCalibration;

// DH deltas of the size UR's controller stores: up to 1 mm and 1 mrad.
DhDeltas RandomDeltas(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-0.001, 0.001);
  DhDeltas d;
  for (int i = 0; i < 6; ++i) {
    d.theta_rad[i] = u(rng);
    d.a_m[i] = u(rng);
    d.d_m[i] = u(rng);
    d.alpha_rad[i] = u(rng);
  }
  d.a_m[5] = 0.0;  // the kinematics YAML has no flange entry (CalibrationFromDh)
  d.alpha_rad[5] = 0.0;
  return d;
}

// Calibrated models of every arm, in both frames, plus one with a tool.
std::vector<UrModel> CalibratedModels() {
  std::mt19937_64 rng(2024);
  std::vector<UrModel> models;
  for (ModelType t : AllModelTypes()) {
    for (BaseFrame f : {BaseFrame::kBase, BaseFrame::kBaseLink}) {
      const UrModel nominal = MakeModel(t, f);
      models.push_back(ApplyCalibration(nominal, PerturbedCalibration(nominal, rng)));
    }
  }
  UrModel tool = MakeModel(ModelType::kUr5e);
  tool.T_flange_tool.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(kPi / 5, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  tool.T_flange_tool.topRightCorner<3, 1>() = Vector3d(0.02, -0.01, 0.15);
  models.push_back(ApplyCalibration(tool, PerturbedCalibration(tool, rng)));
  return models;
}

void KdlPose(const KDL::Frame& f, Vector3d* p, Matrix3d* R) {
  *p = Vector3d(f.p.x(), f.p.y(), f.p.z());
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) (*R)(r, c) = f.M(r, c);
}

TEST(Ur10Calibration, RpyConventionMatchesKdl) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-kPi, kPi);
  for (int s = 0; s < 1000; ++s) {
    const Vector3d rpy(u(rng), u(rng) / 2, u(rng));
    const KDL::Rotation K = KDL::Rotation::RPY(rpy[0], rpy[1], rpy[2]);
    Matrix3d R_kdl;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R_kdl(r, c) = K(r, c);
    ASSERT_TRUE(MatricesNear(RotationFromRpy(rpy), R_kdl, 1e-15));
    // Round trip away from pitch = ±π/2 (where roll and yaw are not separable).
    ASSERT_TRUE(MatricesNear(RpyFromRotation(RotationFromRpy(rpy)), rpy, 1e-12));
  }
}

// Two code paths for one chain: the DH recursion of a nominal model and the calibrated chain of
// the same table in ur_description form. Both multiply seven rigid transforms of O(1) m in double
// precision (plus atan2/sin/cos of the origin angles), so they agree far below 1e-12.
TEST(Ur10Calibration, DhTableInUrdfFormHasTheSameKinematics) {
  std::mt19937_64 rng(11);
  for (ModelType t : AllModelTypes()) {
    const UrModel dh = MakeModel(t, BaseFrame::kBaseLink);
    const UrModel urdf = ApplyCalibration(dh, CalibrationFromDh(dh));
    ASSERT_TRUE(urdf.is_calibrated());
    Ur10Data a(dh), b(urdf);
    for (int s = 0; s < 500; ++s) {
      const Vector6d q = RandomQ(rng);
      ComputeKinematics(dh, q, &a);
      ComputeKinematics(urdf, q, &b);
      ASSERT_TRUE(MatricesNear(a.p_BE, b.p_BE, 1e-12)) << ToString(t);
      ASSERT_TRUE(MatricesNear(a.R_BE, b.R_BE, 1e-12)) << ToString(t);
      ASSERT_TRUE(MatricesNear(a.J_geometric, b.J_geometric, 1e-12)) << ToString(t);
    }
  }
}

// UR's controller form (DH deltas, still a DH model) and the ur_description form of the same
// deltas give the same arm.
TEST(Ur10Calibration, DhDeltasAgreeWithTheirUrdfForm) {
  std::mt19937_64 rng(12);
  for (ModelType t : AllModelTypes()) {
    const UrModel nominal = MakeModel(t);
    const UrModel dh = ApplyDhDeltas(nominal, RandomDeltas(rng));
    EXPECT_FALSE(dh.is_calibrated());
    const UrModel urdf = ApplyCalibration(nominal, CalibrationFromDh(dh));
    Ur10Data a(dh), b(urdf), n(nominal);
    double moved = 0.0;
    for (int s = 0; s < 500; ++s) {
      const Vector6d q = RandomQ(rng);
      ComputeKinematics(dh, q, &a);
      ComputeKinematics(urdf, q, &b);
      ComputeKinematics(nominal, q, &n);
      ASSERT_TRUE(MatricesNear(a.p_BE, b.p_BE, 1e-12)) << ToString(t);
      ASSERT_TRUE(MatricesNear(a.J_geometric, b.J_geometric, 1e-12)) << ToString(t);
      moved = std::max(moved, (a.p_BE - n.p_BE).norm());
    }
    // The deltas matter: the TCP moves by millimetres (so the comparison above can fail).
    EXPECT_GT(moved, 1e-4) << ToString(t);
  }
}

TEST(Ur10Calibration, CalibratedForwardKinematicsMatchesKdl) {
  std::mt19937_64 rng(21);
  for (const UrModel& model : CalibratedModels()) {
    const KDL::Chain chain = lyapac::kdl_reference::MakeKdlChain(model);
    ASSERT_EQ(chain.getNrOfJoints(), 6u);
    KDL::ChainFkSolverPos_recursive fk(chain);
    Ur10Data data(model);
    KDL::JntArray jq(6);
    KDL::Frame f;
    double worst = 0.0;
    for (int s = 0; s < 1000; ++s) {
      const Vector6d q = RandomQ(rng);
      for (int i = 0; i < 6; ++i) jq(i) = q[i];
      ASSERT_GE(fk.JntToCart(jq, f), 0);
      ComputeForwardKinematics(model, q, &data);
      Vector3d p;
      Matrix3d R;
      KdlPose(f, &p, &R);
      // The same product of rigid transforms in double precision (KDL builds the origin
      // rotations with its own RPY): entries O(1), round-off far below 1e-12.
      ASSERT_TRUE(MatricesNear(data.p_BE, p, 1e-12)) << ToString(model.type) << " sample " << s;
      ASSERT_TRUE(MatricesNear(data.R_BE, R, 1e-12)) << ToString(model.type) << " sample " << s;
      worst = std::max(
          {worst, (data.p_BE - p).cwiseAbs().maxCoeff(), (data.R_BE - R).cwiseAbs().maxCoeff()});
    }
    std::printf("calibrated FK vs KDL %-6s %-9s max |error| %.3g\n",
                std::string(ToString(model.type)).c_str(),
                std::string(ToString(model.frame)).c_str(), worst);
  }
}

TEST(Ur10Calibration, CalibratedJacobiansMatchKdl) {
  std::mt19937_64 rng(22);
  for (const UrModel& model : CalibratedModels()) {
    const KDL::Chain chain = lyapac::kdl_reference::MakeKdlChain(model);
    KDL::ChainJntToJacSolver jac_solver(chain);
    Ur10Data data(model);
    KDL::JntArray jq(6);
    KDL::Jacobian jac(6);
    double worst = 0.0;
    for (int s = 0; s < 1000; ++s) {
      const Vector6d q = RandomQ(rng);
      for (int i = 0; i < 6; ++i) jq(i) = q[i];
      ASSERT_GE(jac_solver.JntToJac(jq, jac), 0);
      ComputeKinematics(model, q, &data);
      ASSERT_TRUE(MatricesNear(data.J_geometric, jac.data, 1e-12)) << ToString(model.type);
      ASSERT_TRUE(MatricesNear(data.J_position, jac.data.topRows<3>(), 1e-12));
      worst = std::max(worst, (data.J_geometric - jac.data).cwiseAbs().maxCoeff());
    }
    std::printf("calibrated J vs KDL  %-6s %-9s max |error| %.3g\n",
                std::string(ToString(model.type)).c_str(),
                std::string(ToString(model.frame)).c_str(), worst);
  }
}

TEST(Ur10Calibration, CalibratedJacobiansMatchCentralDifferences) {
  // As Ur10Kinematics.JacobiansMatchCentralDifferences: h = ε^(1/3), truncation h²/6·|∂³f| and
  // round-off ε·|f|/h both ≲ 1e-10 for |f|, |∂³f| ≲ 2.5 m; tolerance 1e-9.
  const double h = std::cbrt(std::numeric_limits<double>::epsilon());
  std::mt19937_64 rng(23);
  for (const UrModel& model : CalibratedModels()) {
    Ur10Data data(model), plus(model), minus(model);
    for (int s = 0; s < 200; ++s) {
      const Vector6d q = RandomQ(rng);
      ComputeKinematics(model, q, &data);
      Matrix6d J_fd;
      for (int i = 0; i < 6; ++i) {
        Vector6d qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        ComputeForwardKinematics(model, qp, &plus);
        ComputeForwardKinematics(model, qm, &minus);
        J_fd.block<3, 1>(0, i) = (plus.p_BE - minus.p_BE) / (2 * h);
        const Matrix3d S = (plus.R_BE - minus.R_BE) / (2 * h) * data.R_BE.transpose();
        J_fd.block<3, 1>(3, i) =
            Vector3d(S(2, 1) - S(1, 2), S(0, 2) - S(2, 0), S(1, 0) - S(0, 1)) / 2;
      }
      ASSERT_TRUE(MatricesNear(data.J_geometric, J_fd, 1e-9)) << ToString(model.type);
    }
  }
}

// The calibrated chain's own bound: see Ur10Kinematics.SecondDerivativeBoundHoldsForEveryModel
// for the difference quotient and its error (below 1e-6).
TEST(Ur10Calibration, SecondDerivativeBoundHoldsForCalibratedChains) {
  std::mt19937_64 rng(24);
  std::normal_distribution<double> n(0.0, 1.0);
  const double h = 1e-4;
  for (const UrModel& model : CalibratedModels()) {
    // From the calibrated origins, not the DH table (whose |a| + |d| terms give a looser one).
    const double H = FkSecondDerivativeBound(model);
    UrModel nominal = model;
    nominal.calibration.reset();
    EXPECT_NE(H, FkSecondDerivativeBound(nominal)) << ToString(model.type);
    Ur10Data d0(model), dp(model), dm(model);
    double worst = 0.0;
    for (int s = 0; s < 2000; ++s) {
      const Vector6d q = RandomQ(rng);
      Vector6d v;
      for (int i = 0; i < 6; ++i) v[i] = n(rng);
      v.normalize();
      ComputeForwardKinematics(model, q, &d0);
      ComputeForwardKinematics(model, q + h * v, &dp);
      ComputeForwardKinematics(model, q - h * v, &dm);
      const double second = ((dp.p_BE - 2.0 * d0.p_BE + dm.p_BE) / (h * h)).norm();
      ASSERT_LE(second, H + 1e-6) << ToString(model.type) << " sample " << s;
      worst = std::max(worst, second);
    }
    // Not vacuous: the sampled maximum is within a factor 10 of the bound.
    EXPECT_GT(worst, H / 10.0) << ToString(model.type);
  }
}

TEST(Ur10Calibration, BadValuesAreRefusedWithTheFieldNamed) {
  const UrModel nominal = MakeModel(ModelType::kUr5e);
  struct Case {
    int joint;
    int index;  // 0..2 xyz, 3..5 rpy
    double value;
    const char* field;
  };
  const Case cases[] = {
      {2, 0, std::numeric_limits<double>::quiet_NaN(), "kinematics.forearm.x"},
      {4, 5, std::numeric_limits<double>::infinity(), "kinematics.wrist_2.yaw"},
      {1, 3, 90.0, "kinematics.upper_arm.roll"},  // degrees instead of radians
      {3, 0, -392.2, "kinematics.wrist_1.x"},     // millimetres instead of metres
      {0, 2, 162.5, "kinematics.shoulder.z"},     // millimetres
      {5, 4, 2 * kPi + 1e-9, "kinematics.wrist_3.pitch"},
  };
  for (const Case& c : cases) {
    Calibration cal = CalibrationFromDh(nominal);
    cal.source = "bad.yaml";
    if (c.index < 3) {
      cal.joints[c.joint].xyz_m[c.index] = c.value;
    } else {
      cal.joints[c.joint].rpy_rad[c.index - 3] = c.value;
    }
    try {
      ApplyCalibration(nominal, cal);
      FAIL() << "expected std::invalid_argument for " << c.field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    }
  }
}

TEST(Ur10Calibration, ACalibrationOfAnotherModelIsRefused) {
  const Calibration ur10 = CalibrationFromDh(MakeModel(ModelType::kUr10));
  try {
    ApplyCalibration(MakeModel(ModelType::kUr5e), ur10);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ur5e"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("another model"), std::string::npos) << e.what();
  }
  // Its own nominal chain is 0 m away; a 2 mm / 2 mrad calibration a few mm.
  std::mt19937_64 rng(3);
  const UrModel ur5e = MakeModel(ModelType::kUr5e);
  EXPECT_LT(CalibrationDeviation(ur5e, ApplyCalibration(ur5e, CalibrationFromDh(ur5e))), 1e-12);
  const double dev =
      CalibrationDeviation(ur5e, ApplyCalibration(ur5e, PerturbedCalibration(ur5e, rng)));
  EXPECT_GT(dev, 1e-3);
  EXPECT_LT(dev, kMaxCalibrationDeviationM);
}

TEST(Ur10Calibration, DhDeltasAreChecked) {
  DhDeltas d;
  d.d_m[3] = std::numeric_limits<double>::quiet_NaN();
  try {
    ApplyDhDeltas(MakeUr10e(), d);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("delta_d[3]"), std::string::npos) << e.what();
  }
  UrModel m = MakeUr10e();
  m.dh[5].a_m = 0.001;
  EXPECT_THROW(CalibrationFromDh(m), std::invalid_argument);
  const UrModel cal = ApplyCalibration(MakeUr10e(), CalibrationFromDh(MakeUr10e()));
  EXPECT_THROW(ApplyDhDeltas(cal, DhDeltas{}), std::invalid_argument);
}

}  // namespace
}  // namespace lyapac::ur
