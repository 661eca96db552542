// Closed-form inverse kinematics (ur/ik.h): FK → IK round trips over random configurations of
// every arm, the singular and unreachable cases, calibrated models, bad inputs, and (built as
// ur_ik_kdl_test with LYAPAC_IK_KDL_TESTS) KDL's numerical IK converging to the same branches.
#include "ur/ik.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <ostream>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/ur/perturbed_calibration.h"
#include "ur/calibration.h"
#include "ur/kinematics.h"

#ifdef LYAPAC_IK_KDL_TESTS
#include <kdl/utilities/utility.h>

#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/jntarray.hpp>

#include "kdl_reference/kdl_chain.h"
#endif

namespace lyapac::ur {

// Names in GoogleTest's messages (found by argument-dependent lookup, so outside the unnamed
// namespace).
void PrintTo(IkFailure failure, std::ostream* os) { *os << ToString(failure); }
void PrintTo(const IkBranch& branch, std::ostream* os) { *os << ToString(branch); }

namespace {

constexpr double kPi = std::numbers::pi;
// FK → IK → FK reproduces the pose to this (position [m] and rotation Frobenius): both passes
// round at ~1e-16 relative on metre-scale chains of seven transforms, so 1e-12 leaves a factor
// of ~1000 for the amplification near (not at) singular configurations.
constexpr double kPoseTol = 1e-12;
// A branch equals the sampled q to this [rad] away from singularities: the closed form's
// round-off divided by the sines of the skip criterion below (≥ 1e-3), ~1e-13 (measured worst
// 6e-12 over the 10 000 samples of RandomConfigurationsRoundTripOnEveryArm).
constexpr double kJointTol = 1e-9;
// Samples with a sine below this (wrist |sin q5|, elbow |sin q3|, shoulder ρ / r) are near a
// singularity, where joint angles are ill-conditioned; they are skipped for the joint check.
constexpr double kNearSingular = 1e-3;

Vector6d RandomQ(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-2 * kPi, 2 * kPi);
  Vector6d q;
  for (int i = 0; i < 6; ++i) q[i] = u(rng);
  return q;
}

Matrix4d Pose(const UrModel& model, const Vector6d& q) {
  Ur10Data data(model);
  ComputeForwardKinematics(model, q, &data);
  return TcpTransform(data);
}

struct PoseError {
  double position = 0.0;
  double rotation = 0.0;
  double max() const { return std::max(position, rotation); }
};

PoseError Residual(const UrModel& model, const Vector6d& q, const Matrix4d& T) {
  const Matrix4d F = Pose(model, q);
  return {(F.topRightCorner<3, 1>() - T.topRightCorner<3, 1>()).norm(),
          (F.topLeftCorner<3, 3>() - T.topLeftCorner<3, 3>()).norm()};
}

// max_i |q_i − r_i| modulo 2π.
double JointDistance(const Vector6d& q, const Vector6d& r) {
  double d = 0.0;
  for (int i = 0; i < 6; ++i) d = std::max(d, std::abs(std::remainder(q[i] - r[i], 2 * kPi)));
  return d;
}

// The smallest of the three singularity measures of q, from the FK frames (independent of the
// IK's own formulas): |sin q5|, |sin q3| and ρ / r, ρ the wrist centre's distance along frame
// 1's x axis (from the base axis, in the arm plane), r its horizontal distance.
double SingularityMeasure(const UrModel& model, const Vector6d& q) {
  Ur10Data data(model);
  ComputeForwardKinematics(model, q, &data);
  const Vector3d p5 = data.p_Bi[5] - data.p_Bi[0];
  const double rho = std::abs(data.R_Bi[1].col(0).dot(p5));
  const double r = std::hypot(p5.x(), p5.y());
  return std::min({std::abs(std::sin(q[4])), std::abs(std::sin(q[2])), rho / r});
}

UrModel ToolModel(ModelType type, double angle, const Vector3d& axis, const Vector3d& offset) {
  UrModel m = MakeModel(type);
  m.T_flange_tool.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  m.T_flange_tool.topRightCorner<3, 1>() = offset;
  return m;
}

// Every arm in both frames, plus two with a tool (TCP ≠ flange).
std::vector<UrModel> NominalModels() {
  std::vector<UrModel> models;
  for (ModelType t : AllModelTypes()) {
    for (BaseFrame f : {BaseFrame::kBase, BaseFrame::kBaseLink}) models.push_back(MakeModel(t, f));
  }
  models.push_back(ToolModel(ModelType::kUr10, kPi / 6, Vector3d::UnitX(), {0.01, -0.02, 0.1}));
  models.push_back(ToolModel(ModelType::kUr5e, kPi / 5, {1, 2, 3}, {0.02, -0.01, 0.15}));
  return models;
}

std::string Name(const UrModel& m) {
  return std::string(ToString(m.type)) + "/" + std::string(ToString(m.frame)) +
         (m.T_flange_tool.isIdentity() ? "" : "/tool") + (m.is_calibrated() ? "/calibrated" : "");
}

using testing::PerturbedCalibration;

std::vector<UrModel> CalibratedModels() {
  std::mt19937_64 rng(77);
  std::vector<UrModel> models;
  for (ModelType t : {ModelType::kUr3, ModelType::kUr5e, ModelType::kUr10, ModelType::kUr10e}) {
    const UrModel nominal = MakeModel(t, BaseFrame::kBaseLink);
    models.push_back(ApplyCalibration(nominal, PerturbedCalibration(nominal, rng)));
  }
  const UrModel tool = ToolModel(ModelType::kUr5e, kPi / 5, {1, 2, 3}, {0.02, -0.01, 0.15});
  models.push_back(ApplyCalibration(tool, PerturbedCalibration(tool, rng)));
  return models;
}

#ifndef LYAPAC_IK_KDL_TESTS

TEST(UrIk, BranchNamesAndIndicesRoundTrip) {
  std::set<std::string> names;
  for (int k = 0; k < kNumIkBranches; ++k) {
    const IkBranch b = BranchFromIndex(k);
    EXPECT_EQ(BranchIndex(b), k);
    EXPECT_EQ(IkBranchFromString(ToString(b)), b);
    names.insert(std::string(ToString(b)));
  }
  EXPECT_EQ(names.size(), 8u);
  EXPECT_EQ(ToString(IkBranch{1, -1, 1}), "shoulder+ wrist- elbow+");
  EXPECT_EQ(BranchIndex(IkBranch{-1, 1, -1}), 5);
  EXPECT_THROW(IkBranchFromString("shoulder+"), std::invalid_argument);
  for (const auto& n : kIkFailureNames) EXPECT_EQ(IkFailureFromString(ToString(n.value)), n.value);
  EXPECT_THROW(IkFailureFromString("singular"), std::invalid_argument);
  EXPECT_TRUE(IsSingular(IkFailure::kWristSingular));
  EXPECT_FALSE(IsSingular(IkFailure::kElbowUnreachable));
}

TEST(UrIk, DefaultOptionsAreValid) {
  std::string why;
  EXPECT_TRUE(IkOptions{}.IsValid(&why)) << why;
}

TEST(UrIk, RandomConfigurationsRoundTripOnEveryArm) {
  std::mt19937_64 rng(28);
  constexpr int kSamplesPerModel = 500;
  int samples = 0, skipped = 0, branches_checked = 0, unreachable = 0;
  double worst_pose = 0.0, worst_joint = 0.0;
  for (const UrModel& model : NominalModels()) {
    ASSERT_TRUE(HasClosedFormGeometry(model)) << Name(model);
    for (int s = 0; s < kSamplesPerModel; ++s) {
      const Vector6d q = RandomQ(rng);
      const Matrix4d T = Pose(model, q);
      const IkSolutions sol = SolveIk(model, T);
      ++samples;
      ASSERT_GE(sol.count, 1) << Name(model) << " sample " << s;
      for (int k = 0; k < kNumIkBranches; ++k) {
        if (!sol.valid[k]) {
          // The other shoulder or wrist side may need a longer arm than the UR has.
          EXPECT_EQ(sol.why[k], IkFailure::kElbowUnreachable) << Name(model) << " " << k;
          ++unreachable;
          continue;
        }
        EXPECT_EQ(sol.refine_iterations[k], 0);
        const PoseError e = Residual(model, sol.q[k], T);
        worst_pose = std::max(worst_pose, e.max());
        ASSERT_LE(e.position, kPoseTol) << Name(model) << " sample " << s << " branch " << k;
        ASSERT_LE(e.rotation, kPoseTol) << Name(model) << " sample " << s << " branch " << k;
        ++branches_checked;
        for (int i = 0; i < 6; ++i) {
          ASSERT_GT(sol.q[k][i], -kPi);
          ASSERT_LE(sol.q[k][i], kPi);
        }
      }
      if (SingularityMeasure(model, q) < kNearSingular) {
        ++skipped;
        continue;
      }
      // Exactly one branch is q modulo 2π, and it is the branch BranchOf names; every other
      // branch is labelled by BranchOf as the branch it was returned as.
      int matches = 0;
      const int expected = BranchIndex(BranchOf(model, q));
      for (int k = 0; k < kNumIkBranches; ++k) {
        if (!sol.valid[k]) continue;
        EXPECT_EQ(sol.why[k], IkFailure::kNone);
        const double d = JointDistance(sol.q[k], q);
        if (d <= kJointTol) {
          ++matches;
          worst_joint = std::max(worst_joint, d);
          EXPECT_EQ(k, expected) << Name(model) << " sample " << s;
        }
        if (SingularityMeasure(model, sol.q[k]) >= kNearSingular) {
          EXPECT_EQ(BranchIndex(BranchOf(model, sol.q[k])), k) << Name(model) << " sample " << s;
        }
      }
      EXPECT_EQ(matches, 1) << Name(model) << " sample " << s;
    }
  }
  std::printf(
      "%d samples, %d valid branches (%d unreachable), worst FK residual %.2e, worst "
      "joint error %.2e rad, %d skipped near singularities\n",
      samples, branches_checked, unreachable, worst_pose, worst_joint, skipped);
  // The three near-singular bands cover ~3 · 2·1e-3/π ≈ 0.2 % of the sampled box.
  EXPECT_LT(skipped, samples / 100);
}

TEST(UrIk, DhOffsetsAndLengthDeltasKeepTheClosedForm) {
  // θ, a2, a3, d1, d4, d5, d6 deltas keep the UR structure: the closed form stays exact.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.01, 0.01);
  DhDeltas deltas;
  for (int i = 0; i < 6; ++i) {
    deltas.theta_rad[i] = u(rng);
    deltas.d_m[i] = (i == 1 || i == 2) ? 0.0 : u(rng);
  }
  deltas.a_m[1] = u(rng);
  deltas.a_m[2] = u(rng);
  const UrModel model = ApplyDhDeltas(MakeModel(ModelType::kUr10e), deltas);
  ASSERT_TRUE(HasClosedFormGeometry(model));
  for (int s = 0; s < 500; ++s) {
    const Vector6d q = RandomQ(rng);
    const Matrix4d T = Pose(model, q);
    const IkSolutions sol = SolveIk(model, T);
    for (int k = 0; k < kNumIkBranches; ++k) {
      if (sol.valid[k]) {
        ASSERT_LE(Residual(model, sol.q[k], T).max(), kPoseTol);
      }
    }
    if (SingularityMeasure(model, q) < kNearSingular) continue;
    const int k = BranchIndex(BranchOf(model, q));
    EXPECT_LE(JointDistance(sol.q[k], q), kJointTol) << "sample " << s;
  }
}

TEST(UrIk, UnreachablePosesHaveNoSolutionAndSayWhy) {
  const UrModel model = MakeUr10();
  // 3 m from the base: beyond the elbow's reach (|a2| + |a3| ≈ 1.18 m).
  Matrix4d T = Matrix4d::Identity();
  T.topRightCorner<3, 1>() = Vector3d(3.0, 0.0, 0.5);
  IkSolutions sol = SolveIk(model, T);
  EXPECT_EQ(sol.count, 0);
  for (int k = 0; k < kNumIkBranches; ++k) {
    EXPECT_FALSE(sol.valid[k]);
    EXPECT_EQ(sol.why[k], IkFailure::kElbowUnreachable) << k;
    EXPECT_TRUE(sol.q[k].array().isNaN().all());
  }
  // The wrist centre on the base axis: inside the cylinder r < d4 no shoulder angle works.
  T.topRightCorner<3, 1>() = Vector3d(0.0, 0.0, 0.5 + model.dh[5].d_m);  // z6 = z_B
  sol = SolveIk(model, T);
  EXPECT_EQ(sol.count, 0);
  for (int k = 0; k < kNumIkBranches; ++k) EXPECT_EQ(sol.why[k], IkFailure::kShoulderUnreachable);
  const IkNearest nearest = NearestBranch(model, T, Vector6d::Zero());
  EXPECT_FALSE(nearest.valid);
  EXPECT_EQ(nearest.index, -1);
  EXPECT_EQ(nearest.why, IkFailure::kShoulderUnreachable);
}

TEST(UrIk, WristSingularPoseIsFlaggedAndKeepsTheChosenQ6) {
  // At sin q5 = 0 the axis of joint 6 is parallel to those of joints 2, 3, 4: the pose fixes a
  // one-parameter family (q6 with q2, q3, q4 following), and q6 is the caller's choice.
  for (const UrModel& model : NominalModels()) {
    for (double q5 : {0.0, kPi}) {
      Vector6d q;
      q << 0.4, -1.1, 1.2, -0.7, q5, 0.9;
      const Matrix4d T = Pose(model, q);
      for (double q6_choice : {0.0, 0.7, q[5]}) {
        IkOptions o;
        o.wrist_singular_q6_rad = q6_choice;
        const IkSolutions sol = SolveIk(model, T, o);
        int singular = 0, matches = 0;
        for (int k = 0; k < kNumIkBranches; ++k) {
          if (!sol.valid[k]) continue;
          EXPECT_LE(Residual(model, sol.q[k], T).max(), kPoseTol) << Name(model) << " " << k;
          if (sol.why[k] == IkFailure::kWristSingular) {
            ++singular;
            EXPECT_EQ(sol.q[k][5], q6_choice);
          }
          if (JointDistance(sol.q[k], q) <= kJointTol) {
            ++matches;
            EXPECT_EQ(sol.why[k], IkFailure::kWristSingular) << Name(model) << " " << k;
          }
        }
        EXPECT_GE(singular, 2) << Name(model);
        // With q's own q6 the family member is q, on both wrist signs (they coincide).
        EXPECT_EQ(matches, q6_choice == q[5] ? 2 : 0) << Name(model) << " q5 " << q5;
      }
      // NearestBranch keeps the seed's q6, so from the sampled q it returns q itself.
      const IkNearest n = NearestBranch(model, T, q);
      ASSERT_TRUE(n.valid);
      EXPECT_EQ(n.why, IkFailure::kWristSingular);
      EXPECT_LE(JointDistance(n.q, q), kJointTol) << Name(model);
      EXPECT_LE(n.distance_rad, kJointTol);
    }
  }
}

TEST(UrIk, ShoulderAndElbowSingularPosesAreFlagged) {
  for (const UrModel& model : NominalModels()) {
    const double a2 = model.dh[1].a_m, a3 = model.dh[2].a_m, d5 = model.dh[4].d_m;
    // Shoulder: the wrist centre in the arm plane on the base axis, a2 c2 + a3 c23 + d5 s234 = 0;
    // with q3, q4 fixed that is A cos q2 + B sin q2 = 0.
    Vector6d q;
    q << 0.3, 0.0, 1.1, -0.6, 1.0, 0.2;
    const double A = a2 + a3 * std::cos(q[2]) + d5 * std::sin(q[2] + q[3]);
    const double B = -a3 * std::sin(q[2]) + d5 * std::cos(q[2] + q[3]);
    q[1] = std::atan2(-A, B);
    Matrix4d T = Pose(model, q);
    IkSolutions sol = SolveIk(model, T);
    int matches = 0;
    for (int k = 0; k < kNumIkBranches; ++k) {
      if (!sol.valid[k]) continue;
      // Both shoulder roots are one: every branch sits on the fold.
      EXPECT_EQ(sol.why[k], IkFailure::kShoulderSingular) << Name(model) << " " << k;
      EXPECT_LE(Residual(model, sol.q[k], T).max(), kPoseTol) << Name(model) << " " << k;
      // At the fold θ1 is known only to ~√ε (the two shoulder roots merge).
      if (JointDistance(sol.q[k], q) <= 1e-6) ++matches;
    }
    EXPECT_EQ(matches, 2) << Name(model);  // shoulder+ and shoulder− coincide

    // Elbow: q3 = 0, the arm stretched.
    q << 0.3, -1.2, 0.0, -0.6, 1.0, 0.2;
    T = Pose(model, q);
    sol = SolveIk(model, T);
    matches = 0;
    for (int k = 0; k < kNumIkBranches; ++k) {
      if (!sol.valid[k]) continue;
      EXPECT_LE(Residual(model, sol.q[k], T).max(), kPoseTol) << Name(model) << " " << k;
      if (JointDistance(sol.q[k], q) <= 1e-6) {
        ++matches;
        EXPECT_EQ(sol.why[k], IkFailure::kElbowSingular) << Name(model) << " " << k;
      }
    }
    EXPECT_EQ(matches, 2) << Name(model);  // elbow+ and elbow− coincide
  }
}

// Checks one refined solution set: every valid branch reproduces T on the model's own FK, no two
// valid branches are one solution; returns whether q is among them (modulo 2π).
bool CheckRefined(const UrModel& model, const Vector6d& q, const Matrix4d& T,
                  const IkSolutions& sol, double* worst) {
  bool found = false;
  for (int k = 0; k < kNumIkBranches; ++k) {
    if (!sol.valid[k]) continue;
    const PoseError e = Residual(model, sol.q[k], T);
    *worst = std::max(*worst, e.max());
    EXPECT_LE(e.max(), kPoseTol) << Name(model) << " branch " << k;
    for (int j = 0; j < k; ++j) {
      if (sol.valid[j]) {
        EXPECT_GT(JointDistance(sol.q[j], sol.q[k]), kJointTol) << j << " " << k;
      }
    }
    found = found || JointDistance(sol.q[k], q) <= kJointTol;
  }
  return found;
}

// Sines below this from a nominal fold are "near" for a calibrated arm: a millimetre calibration
// moves the folds, and on the UR3 (the smallest arm) 7 mm of TCP deviation is a sine of ~0.3
// (r − d4 = r (1 − cos α) ≈ r sin²α / 2 at the shoulder, likewise at the elbow).
constexpr double kNearCalibratedFold = 0.3;

TEST(UrIk, CalibratedModelsAreRefinedOnTheirOwnKinematics) {
  std::mt19937_64 rng(99);
  int samples = 0, far = 0, missed = 0, missed_far = 0, refined = 0, not_converged = 0;
  int duplicates = 0, most_iterations = 0;
  double worst = 0.0;
  for (const UrModel& model : CalibratedModels()) {
    ASSERT_FALSE(HasClosedFormGeometry(model));
    for (int s = 0; s < 400; ++s) {
      const Vector6d q = RandomQ(rng);
      const Matrix4d T = Pose(model, q);
      const IkSolutions sol = SolveIk(model, T);
      ++samples;
      const bool found = CheckRefined(model, q, T, sol, &worst);
      for (int k = 0; k < kNumIkBranches; ++k) {
        refined += sol.valid[k];
        not_converged += sol.why[k] == IkFailure::kNotConverged;
        duplicates += sol.why[k] == IkFailure::kDuplicate;
        if (sol.valid[k]) most_iterations = std::max(most_iterations, sol.refine_iterations[k]);
      }
      const bool is_far = SingularityMeasure(model, q) >= kNearCalibratedFold;
      far += is_far;
      missed += !found;
      missed_far += is_far && !found;
    }
  }
  std::printf(
      "%d calibrated samples (%d far from a fold), %d refined branches, worst FK residual "
      "%.2e, at most %d Newton steps; %d not converged, %d duplicates dropped; q missed "
      "in %d samples (%d far from a fold)\n",
      samples, far, refined, worst, most_iterations, not_converged, duplicates, missed, missed_far);
  // Measured on 18 000 samples of every arm (ik.cc, kSeedMinSine): 0.3 % missed, none far from a
  // fold; 0.6 % of the branches did not converge.
  EXPECT_LE(missed, samples / 100);
  EXPECT_LE(missed_far, far / 1000);
  EXPECT_LE(not_converged, refined / 50);
}

TEST(UrIk, DhDeltasOffTheStructureAreRefined) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.001, 0.001);
  DhDeltas deltas;
  for (int i = 0; i < 6; ++i) {
    deltas.theta_rad[i] = u(rng);
    deltas.a_m[i] = u(rng);
    deltas.d_m[i] = u(rng);
    deltas.alpha_rad[i] = u(rng);
  }
  const UrModel model = ApplyDhDeltas(MakeModel(ModelType::kUr5), deltas);
  ASSERT_FALSE(HasClosedFormGeometry(model));
  int far = 0, missed_far = 0;
  double worst = 0.0;
  for (int s = 0; s < 400; ++s) {
    const Vector6d q = RandomQ(rng);
    const Matrix4d T = Pose(model, q);
    const bool found = CheckRefined(model, q, T, SolveIk(model, T), &worst);
    if (SingularityMeasure(model, q) < kNearCalibratedFold) continue;
    ++far;
    missed_far += !found;
  }
  EXPECT_LE(worst, kPoseTol);
  EXPECT_LE(missed_far, far / 1000);
}

TEST(UrIk, NearestBranchReturnsTheSeedsConfiguration) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> noise(-1e-3, 1e-3);
  for (const UrModel& model : NominalModels()) {
    for (int s = 0; s < 100; ++s) {
      const Vector6d q = RandomQ(rng);  // within the ±2π limits
      if (SingularityMeasure(model, q) < kNearSingular) continue;
      Vector6d seed = q;
      for (int i = 0; i < 6; ++i) seed[i] += noise(rng);
      const IkNearest n = NearestBranch(model, Pose(model, q), seed);
      ASSERT_TRUE(n.valid);
      EXPECT_EQ(n.index, BranchIndex(BranchOf(model, q)));
      EXPECT_EQ(n.branch, BranchOf(model, q));
      EXPECT_EQ(n.why, IkFailure::kNone);
      // Not only modulo 2π: the equivalent nearest the seed is q itself.
      EXPECT_LE((n.q - q).cwiseAbs().maxCoeff(), kJointTol) << Name(model) << " sample " << s;
      EXPECT_NEAR(n.distance_rad, (q - seed).norm(), kJointTol);
    }
  }
}

TEST(UrIk, NearestEquivalentRespectsTheJointLimits) {
  UrModel model = MakeUr10();
  model.q_min_rad[0] = 0.0;
  model.q_max_rad[0] = 1.0;
  Vector6d q = Vector6d::Constant(0.5), seed = Vector6d::Constant(10.0), out;
  EXPECT_TRUE(NearestEquivalent(model, q, seed, &out));
  EXPECT_NEAR(out[0], 0.5, 1e-12);  // the only one within [0, 1]
  EXPECT_NEAR(out[1], 0.5, 1e-12);  // 0.5 + 2π lies beyond the UR10's 2π
  seed[2] = -5.0;
  EXPECT_TRUE(NearestEquivalent(model, q, seed, &out));
  EXPECT_NEAR(out[2], 0.5 - 2 * kPi, 1e-12);
  q[0] = 2.0;
  EXPECT_FALSE(NearestEquivalent(model, q, seed, &out));  // 2 + 2πk misses [0, 1]

  // ShiftToSeed drops the branches whose q1 has no equivalent within [0, 1].
  const Vector6d q_true = (Vector6d() << 0.5, -1.2, 1.3, -1.6, -1.57, 0.3).finished();
  IkSolutions sol = SolveIk(model, Pose(model, q_true));
  ASSERT_EQ(sol.count, 8);
  ShiftToSeed(model, q_true, &sol);
  int kept = 0;
  for (int k = 0; k < kNumIkBranches; ++k) {
    if (sol.valid[k]) {
      ++kept;
      EXPECT_GE(sol.q[k][0], 0.0);
      EXPECT_LE(sol.q[k][0], 1.0);
    } else {
      EXPECT_EQ(sol.why[k], IkFailure::kOutsideJointLimits);
    }
  }
  EXPECT_EQ(kept, sol.count);
  EXPECT_GE(kept, 1);
  EXPECT_LT(kept, 8);
}

// EXPECT_THROW plus the message naming `field`.
template <typename F>
void ExpectInvalidArgument(F&& f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "no exception, expected one naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(UrIk, BadInputsThrowNamingTheField) {
  const UrModel model = MakeUr10();
  const Vector6d q = (Vector6d() << 0.1, -1.2, 1.3, -1.6, -1.57, 0.3).finished();
  const Matrix4d T = Pose(model, q);
  Matrix4d bad = T;
  bad(1, 2) = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalidArgument([&] { SolveIk(model, bad); }, "T_base_tcp(1,2)");
  bad = T;
  bad(0, 3) = std::numeric_limits<double>::infinity();
  ExpectInvalidArgument([&] { SolveIk(model, bad); }, "T_base_tcp(0,3)");
  bad = T;
  bad.topLeftCorner<3, 3>() *= 1.0 + 1e-8;  // not orthonormal to 1e-9
  ExpectInvalidArgument([&] { SolveIk(model, bad); }, "T_base_tcp rotation");
  bad = T;
  bad.col(0) = -bad.col(0);  // a reflection
  bad(3, 0) = 0.0;
  ExpectInvalidArgument([&] { SolveIk(model, bad); }, "det");
  bad = T;
  bad(3, 1) = 0.5;
  ExpectInvalidArgument([&] { SolveIk(model, bad); }, "T_base_tcp row 3");
  IkOptions o;
  o.refine_tolerance = 0.0;
  ExpectInvalidArgument([&] { SolveIk(model, T, o); }, "IkOptions.refine_tolerance");
  o = IkOptions{};
  o.max_refine_iterations = -1;
  ExpectInvalidArgument([&] { SolveIk(model, T, o); }, "IkOptions.max_refine_iterations");
  o = IkOptions{};
  o.wrist_singular_q6_rad = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalidArgument([&] { SolveIk(model, T, o); }, "IkOptions.wrist_singular_q6_rad");
  Vector6d seed = q;
  seed[2] = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalidArgument([&] { NearestBranch(model, T, seed); }, "q_seed[2]");
  UrModel no_forearm = model;
  no_forearm.dh[2].a_m = 0.0;
  ExpectInvalidArgument([&] { SolveIk(no_forearm, T); }, "robot.dh[2].a_m");
  // A rotation orthonormal within 1e-9 is accepted.
  bad = T;
  bad.topLeftCorner<3, 3>() *= 1.0 + 1e-11;
  EXPECT_EQ(SolveIk(model, bad).count, 8);
}

#else  // LYAPAC_IK_KDL_TESTS

// KDL's Rotation::GetRotAngle takes a rotation within KDL::epsilon (1e-6) of the identity for
// the identity, so its IK error has no orientation part below ~5e-7 rad and LMA stops there
// (measured: joints 6e-7 rad from the solution). Lowered to 1e-14 for the test, then restored.
class KdlEpsilon {
 public:
  explicit KdlEpsilon(double eps) : saved_(KDL::epsilon) { KDL::epsilon = eps; }
  ~KdlEpsilon() { KDL::epsilon = saved_; }
  KdlEpsilon(const KdlEpsilon&) = delete;
  KdlEpsilon& operator=(const KdlEpsilon&) = delete;

 private:
  double saved_;
};

// Near a fold of sine s the neighbouring branch lies ~2s away in joint space: with seeds up to
// 0.02 rad per joint (0.05 in norm) off, branches with s < 0.05 are skipped, or KDL may rightly
// converge to the neighbour.
constexpr double kKdlNearSingular = 0.05;

// From a seed 0.02 rad (per joint) from a branch solution, KDL's Levenberg-Marquardt IK
// converges to that same solution: an independent check of every branch (and, on calibrated
// models, of the refined ones).
TEST(UrIkKdl, NumericalIkFromANearbySeedFindsTheSameBranch) {
  const KdlEpsilon kdl_epsilon(1e-14);
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> noise(-0.02, 0.02);
  std::vector<UrModel> models = NominalModels();
  for (const UrModel& m : CalibratedModels()) models.push_back(m);
  int solved = 0;
  double worst = 0.0;
  for (const UrModel& model : models) {
    const KDL::Chain chain = lyapac::kdl_reference::MakeKdlChain(model);
    // Unit weights on position [m] and rotation [rad]; stop at a weighted error of 1e-12 (or
    // when the joint increment or the gradient falls below 1e-15, i.e. at round-off).
    Eigen::Matrix<double, 6, 1> L = Eigen::Matrix<double, 6, 1>::Ones();
    KDL::ChainIkSolverPos_LMA lma(chain, L, 1e-12, 1000, 1e-15);
    KDL::JntArray seed(6), out(6);
    for (int s = 0; s < 40; ++s) {
      const Vector6d q = RandomQ(rng);
      const Matrix4d T = Pose(model, q);
      KDL::Frame goal;
      for (int r = 0; r < 3; ++r) {
        goal.p(r) = T(r, 3);
        for (int c = 0; c < 3; ++c) goal.M(r, c) = T(r, c);
      }
      const IkSolutions sol = SolveIk(model, T);
      for (int k = 0; k < kNumIkBranches; ++k) {
        if (!sol.valid[k] || SingularityMeasure(model, sol.q[k]) < kKdlNearSingular) continue;
        for (int i = 0; i < 6; ++i) seed(i) = sol.q[k][i] + noise(rng);
        const int rc = lma.CartToJnt(seed, goal, out);
        EXPECT_TRUE(rc == KDL::SolverI::E_NOERROR ||
                    rc == KDL::ChainIkSolverPos_LMA::E_INCREMENT_JOINTS_TOO_SMALL)
            << Name(model) << " rc " << rc;
        const Vector6d q_kdl = out.data;
        // LMA stops at a weighted error of 1e-12; a rotation's Frobenius error is √2 its angle.
        EXPECT_LE(Residual(model, q_kdl, T).max(), 1e-11) << Name(model) << " rc " << rc;
        const double d = JointDistance(q_kdl, sol.q[k]);
        worst = std::max(worst, d);
        EXPECT_LE(d, 1e-8) << Name(model) << " sample " << s << " branch " << k;
        ++solved;
      }
    }
  }
  std::printf("%d branch solutions matched by KDL LMA, worst joint difference %.2e rad\n", solved,
              worst);
  EXPECT_GT(solved, 3000);
}

#endif  // LYAPAC_IK_KDL_TESTS

}  // namespace
}  // namespace lyapac::ur
