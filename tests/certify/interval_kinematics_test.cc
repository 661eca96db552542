// certify/interval_kinematics.h: the enclosures contain the float FK and Jacobian at random points
// of the box, and the orocos-kdl reference at the box midpoint.
#include "certify/interval_kinematics.h"

#include <gtest/gtest.h>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <random>
#include <vector>

#include "kdl_reference/kdl_chain.h"
#include "ur/kinematics.h"

namespace {

using namespace lyapac;
using certify::Interval;
using certify::IntervalKinematics;
using certify::JointBox;

std::vector<ur::UrModel> Models() {
  ur::UrModel tool = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  tool.T_flange_tool.topRightCorner<3, 1>() = Vector3d(0.05, -0.02, 0.15);
  tool.T_flange_tool.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(0.3, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  return {ur::MakeUr10(), ur::MakeUr10e(ur::BaseFrame::kBaseLink), tool};
}

JointBox RandomBox(std::mt19937_64& rng, double max_width) {
  std::uniform_real_distribution<double> c(-3.0, 3.0), w(0.0, max_width);
  JointBox b;
  for (auto& q : b) {
    const double lo = c(rng);
    q = Interval(lo, lo + w(rng));
  }
  return b;
}

TEST(IntervalKinematics, ContainsFloatKinematicsAtRandomPointsOfTheBox) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const ur::UrModel& model : Models()) {
    ur::Ur10Data data(model);
    for (int b = 0; b < 200; ++b) {
      const JointBox box = RandomBox(rng, b < 100 ? 0.05 : 0.6);
      IntervalKinematics K;
      certify::ComputeIntervalKinematics(model, box, &K);
      for (int s = 0; s < 20; ++s) {
        Vector6d q;
        for (int i = 0; i < 6; ++i) q[i] = box[i].lo + u(rng) * (box[i].hi - box[i].lo);
        ur::ComputeKinematics(model, q, &data);
        // The float values carry their own rounding: entries O(1) m, a chain of seven products,
        // so ≲ 1e-15 m. Entries that are exactly constant (e.g. joint 6's column is exactly 0 for a
        // TCP on its axis) have enclosures of zero width, so allow that much.
        constexpr double kFloat = 1e-14;
        auto in = [](const Interval& i, double x) {
          return i.lo - kFloat <= x && x <= i.hi + kFloat;
        };
        for (int r = 0; r < 3; ++r) {
          ASSERT_TRUE(in(K.p_BE[r], data.p_BE[r])) << K.p_BE[r].ToString();
          for (int c = 0; c < 6; ++c) {
            ASSERT_TRUE(in(K.J(r, c), data.J_position(r, c)))
                << K.J(r, c).ToString() << " vs " << data.J_position(r, c);
          }
        }
      }
    }
  }
}

TEST(IntervalKinematics, ContainsKdlAtTheBoxMidpoint) {
  std::mt19937_64 rng(5);
  for (const ur::UrModel& model : Models()) {
    const KDL::Chain chain = kdl_reference::MakeKdlChain(model);
    KDL::ChainFkSolverPos_recursive fk(chain);
    KDL::ChainJntToJacSolver jac(chain);
    for (int b = 0; b < 100; ++b) {
      const JointBox box = RandomBox(rng, 0.2);
      KDL::JntArray jq(6);
      for (int i = 0; i < 6; ++i) jq(i) = box[i].mid();
      KDL::Frame f;
      KDL::Jacobian J(6);
      ASSERT_GE(fk.JntToCart(jq, f), 0);
      ASSERT_GE(jac.JntToJac(jq, J), 0);
      IntervalKinematics K;
      certify::ComputeIntervalKinematics(model, box, &K);
      // KDL's float rounding (≲ 1e-15) as above.
      for (int r = 0; r < 3; ++r) {
        EXPECT_LE(std::max(K.p_BE[r].lo - f.p(r), f.p(r) - K.p_BE[r].hi), 1e-14);
        for (int c = 0; c < 6; ++c) {
          EXPECT_LE(std::max(K.J(r, c).lo - J(r, c), J(r, c) - K.J(r, c).hi), 1e-14);
        }
      }
    }
  }
}

TEST(IntervalKinematics, PointBoxIsTightAroundKdl) {
  const ur::UrModel model = ur::MakeUr10();
  const KDL::Chain chain = kdl_reference::MakeKdlChain(model);
  KDL::ChainJntToJacSolver jac(chain);
  KDL::JntArray jq(6);
  JointBox box;
  const double q[6] = {0.3, -1.2, 1.4, -0.7, 1.1, 0.2};
  for (int i = 0; i < 6; ++i) box[i] = Interval(q[i]), jq(i) = q[i];
  KDL::Jacobian J(6);
  ASSERT_GE(jac.JntToJac(jq, J), 0);
  IntervalKinematics K;
  certify::ComputeIntervalKinematics(model, box, &K);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 6; ++c) {
      // A point box: width a few hundred ulps; KDL's own float error is of the same order.
      EXPECT_LE(K.J(r, c).width(), 1e-13);
      EXPECT_LE(std::max(K.J(r, c).lo - J(r, c), J(r, c) - K.J(r, c).hi), 1e-13);
    }
  }
}

}  // namespace
