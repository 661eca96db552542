// lyapac's forward kinematics + 6×6 geometric Jacobian (ur/kinematics.h) against orocos-kdl
// (ChainFkSolverPos_recursive + ChainJntToJacSolver on the chain kdl_reference/kdl_chain.h builds
// from the same DH table), on the same 1024 random configurations, in the same program. After
// the loop every configuration is checked: TCP position, rotation and Jacobian agree to 1e-12
// (absolute; entries are O(1) m, as in tests/ur/kinematics_test.cc).
// Inverse kinematics (ur/ik.h) on the TCP poses of the same configurations: SolveIk's eight
// closed-form branches (nominal UR10) and its refined branches (a calibrated UR10), against KDL's
// ChainIkSolverPos_LMA finding one branch from a seed 0.01 rad per joint off. After the loop:
// every valid branch reproduces the pose to 1e-12 and the branch BranchOf names is q to 1e-9
// (tests/ur/ik_test.cc); KDL's solution is q to 1e-8.
#include <benchmark/benchmark.h>
#include <kdl/utilities/utility.h>

#include <cmath>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <random>
#include <string>
#include <vector>

#include "bench/bench_util.h"
#include "bench/flops.h"
#include "kdl_reference/kdl_chain.h"
#include "ur/calibration.h"
#include "ur/ik.h"
#include "ur/kinematics.h"
#include "ur/model.h"

namespace lyapac::bench {
namespace {

constexpr int kNumConfigs = 1024;  // a power of two: the index wraps with a mask
constexpr double kTol = 1e-12;

const ur::UrModel& Model() {
  static const ur::UrModel model = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  return model;
}

const std::vector<Vector6d>& Configurations() {
  static const std::vector<Vector6d> qs = [] {
    std::mt19937_64 rng(2024);
    std::uniform_real_distribution<double> u(-M_PI, M_PI);
    std::vector<Vector6d> v(kNumConfigs);
    for (auto& q : v)
      for (int i = 0; i < kNumJoints; ++i) q[i] = u(rng);
    return v;
  }();
  return qs;
}

std::vector<KDL::JntArray> KdlConfigurations() {
  std::vector<KDL::JntArray> v;
  v.reserve(kNumConfigs);
  for (const Vector6d& q : Configurations()) {
    KDL::JntArray jq(kNumJoints);
    jq.data = q;
    v.push_back(jq);
  }
  return v;
}

double MaxAbs(const Eigen::Ref<const Eigen::MatrixXd>& a,
              const Eigen::Ref<const Eigen::MatrixXd>& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

// Compares lyapac and KDL on every configuration (outside the timed loop).
void CheckAgainstEachOther(benchmark::State& state, bool with_jacobian) {
  const KDL::Chain chain = lyapac::kdl_reference::MakeKdlChain(Model());
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac_solver(chain);
  ur::Ur10Data data(Model());
  KDL::Frame f;
  KDL::Jacobian jac(kNumJoints);
  KDL::JntArray jq(kNumJoints);
  double worst_p = 0.0, worst_R = 0.0, worst_J = 0.0;
  for (const Vector6d& q : Configurations()) {
    jq.data = q;
    if (fk.JntToCart(jq, f) < 0 || jac_solver.JntToJac(jq, jac) < 0) {
      FailCheck(state, "KDL solver returned an error");
      return;
    }
    ur::ComputeKinematics(Model(), q, &data);
    const Vector3d p(f.p.x(), f.p.y(), f.p.z());
    Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = f.M(r, c);
    worst_p = std::max(worst_p, MaxAbs(data.p_BE, p));
    worst_R = std::max(worst_R, MaxAbs(data.R_BE, R));
    worst_J = std::max(worst_J, MaxAbs(data.J_geometric, jac.data));
  }
  CheckAtMost(state, "p_BE lyapac vs KDL", worst_p, kTol);
  CheckAtMost(state, "R_BE lyapac vs KDL", worst_R, kTol);
  if (with_jacobian) CheckAtMost(state, "J_geometric lyapac vs KDL", worst_J, kTol);
}

// ComputeKinematics: TCP pose, 3×6 position and 6×6 geometric Jacobian.
void BM_FkJacobianLyapac(benchmark::State& state) {
  const auto& qs = Configurations();
  ur::Ur10Data data(Model());
  std::size_t i = 0;
  for (auto _ : state) {
    ur::ComputeKinematics(Model(), qs[i], &data);
    benchmark::DoNotOptimize(data.J_geometric.data());
    benchmark::DoNotOptimize(data.p_BE.data());
    benchmark::ClobberMemory();
    i = (i + 1) & (kNumConfigs - 1);
  }
  CheckAgainstEachOther(state, true);
  SetFlops(state, flops::FkJacobian());
}

// KDL: JntToCart (TCP frame) + JntToJac (6×6 Jacobian at the TCP, in the base frame). The flop
// count is lyapac's for the same result, so the GFLOP/s compare as useful work.
void BM_FkJacobianKdl(benchmark::State& state) {
  const KDL::Chain chain = lyapac::kdl_reference::MakeKdlChain(Model());
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac_solver(chain);
  const std::vector<KDL::JntArray> qs = KdlConfigurations();
  KDL::Frame f;
  KDL::Jacobian jac(kNumJoints);
  std::size_t i = 0;
  for (auto _ : state) {
    fk.JntToCart(qs[i], f);
    jac_solver.JntToJac(qs[i], jac);
    benchmark::DoNotOptimize(&f);
    benchmark::DoNotOptimize(jac.data.data());
    benchmark::ClobberMemory();
    i = (i + 1) & (kNumConfigs - 1);
  }
  CheckAgainstEachOther(state, true);
  SetFlops(state, flops::FkJacobian());
}

// Forward kinematics alone (TCP pose).
void BM_FkLyapac(benchmark::State& state) {
  const auto& qs = Configurations();
  ur::Ur10Data data(Model());
  std::size_t i = 0;
  for (auto _ : state) {
    ur::ComputeForwardKinematics(Model(), qs[i], &data);
    benchmark::DoNotOptimize(data.p_BE.data());
    benchmark::DoNotOptimize(data.R_BE.data());
    benchmark::ClobberMemory();
    i = (i + 1) & (kNumConfigs - 1);
  }
  CheckAgainstEachOther(state, false);
  SetFlops(state, flops::Fk());
}

void BM_FkKdl(benchmark::State& state) {
  const KDL::Chain chain = lyapac::kdl_reference::MakeKdlChain(Model());
  KDL::ChainFkSolverPos_recursive fk(chain);
  const std::vector<KDL::JntArray> qs = KdlConfigurations();
  KDL::Frame f;
  std::size_t i = 0;
  for (auto _ : state) {
    fk.JntToCart(qs[i], f);
    benchmark::DoNotOptimize(&f);
    benchmark::ClobberMemory();
    i = (i + 1) & (kNumConfigs - 1);
  }
  CheckAgainstEachOther(state, false);
  SetFlops(state, flops::Fk());
}

// The TCP poses of Configurations() on `model`.
std::vector<Matrix4d> Poses(const ur::UrModel& model) {
  std::vector<Matrix4d> poses;
  poses.reserve(kNumConfigs);
  ur::Ur10Data data(model);
  for (const Vector6d& q : Configurations()) {
    ur::ComputeForwardKinematics(model, q, &data);
    poses.push_back(ur::TcpTransform(data));
  }
  return poses;
}

// The UR10 with a calibration 1 mm / 1 mrad off its nominal chain (every origin).
const ur::UrModel& CalibratedModel() {
  static const ur::UrModel model = [] {
    ur::Calibration c = ur::CalibrationFromDh(Model());
    for (ur::JointOrigin& o : c.joints) {
      o.xyz_m += Vector3d(1e-3, -1e-3, 1e-3);
      o.rpy_rad += Vector3d(-1e-3, 1e-3, 1e-3);
    }
    return ur::ApplyCalibration(Model(), c);
  }();
  return model;
}

// max_i |a_i − b_i| modulo 2π.
double JointDistance(const Vector6d& a, const Vector6d& b) {
  double d = 0.0;
  for (int i = 0; i < kNumJoints; ++i)
    d = std::max(d, std::abs(std::remainder(a[i] - b[i], 2 * M_PI)));
  return d;
}

// The smallest sine of q's three folds: |sin q5| (wrist), |sin q3| (elbow) and ρ / r, the wrist
// centre's distance from the base axis in the arm plane over its horizontal distance (shoulder).
double FoldSine(const ur::UrModel& model, const Vector6d& q) {
  ur::Ur10Data data(model);
  ur::ComputeForwardKinematics(model, q, &data);
  const Vector3d p5 = data.p_Bi[5] - data.p_Bi[0];
  const double rho = std::abs(data.R_Bi[1].col(0).dot(p5));
  return std::min(
      {std::abs(std::sin(q[4])), std::abs(std::sin(q[2])), rho / std::hypot(p5.x(), p5.y())});
}

// Checks SolveIk on every configuration (outside the timed loop): every valid branch reproduces
// the pose to kTol; on the nominal model the branch BranchOf(q) names is q to 1e-9, on the
// calibrated one q is among the branches except near a fold (see tests/ur/ik_test.cc), counted.
void CheckIk(benchmark::State& state, const ur::UrModel& model) {
  const std::vector<Matrix4d> poses = Poses(model);
  ur::Ur10Data data(model);
  double worst_pose = 0.0, worst_q = 0.0;
  int missed = 0;
  for (int c = 0; c < kNumConfigs; ++c) {
    const Vector6d& q = Configurations()[c];
    const ur::IkSolutions sol = ur::SolveIk(model, poses[c]);
    bool found = false;
    for (int k = 0; k < ur::kNumIkBranches; ++k) {
      if (!sol.valid[k]) continue;
      ur::ComputeForwardKinematics(model, sol.q[k], &data);
      worst_pose = std::max({worst_pose, (data.p_BE - poses[c].topRightCorner<3, 1>()).norm(),
                             (data.R_BE - poses[c].topLeftCorner<3, 3>()).norm()});
      found = found || JointDistance(sol.q[k], q) <= 1e-9;
    }
    missed += !found;
    if (!model.is_calibrated()) {
      const int k = ur::BranchIndex(ur::BranchOf(model, q));
      worst_q = std::max(worst_q, sol.valid[k] ? JointDistance(sol.q[k], q) : INFINITY);
    }
  }
  CheckAtMost(state, "SolveIk FK residual", worst_pose, kTol);
  if (!model.is_calibrated()) CheckAtMost(state, "SolveIk branch BranchOf(q) vs q", worst_q, 1e-9);
  // Measured: 0.3 % of random configurations of 2 mm / 2 mrad calibrations lie near a fold
  // where the refinement misses q (ik.cc); 1 mm here, so 2 % is a loose bound.
  CheckAtMost(state, "SolveIk configurations not recovered (share)",
              static_cast<double>(missed) / kNumConfigs, model.is_calibrated() ? 0.02 : 0.0);
}

// SolveIk: all eight closed-form branches of a TCP pose (nominal UR10, base_link).
void BM_SolveIk(benchmark::State& state) {
  const std::vector<Matrix4d> poses = Poses(Model());
  std::size_t i = 0;
  long branches = 0;
  for (auto _ : state) {
    const ur::IkSolutions sol = ur::SolveIk(Model(), poses[i]);
    benchmark::DoNotOptimize(sol.q.data());
    benchmark::ClobberMemory();
    branches += sol.count;
    i = (i + 1) & (kNumConfigs - 1);
  }
  CheckIk(state, Model());
  state.counters["branches"] =
      benchmark::Counter(static_cast<double>(branches), benchmark::Counter::kAvgIterations);
}

// SolveIk on the calibrated UR10: the closed form as seed, then path tracking and Newton steps
// on the calibrated FK for every branch.
void BM_SolveIkCalibrated(benchmark::State& state) {
  const std::vector<Matrix4d> poses = Poses(CalibratedModel());
  std::size_t i = 0;
  long branches = 0;
  for (auto _ : state) {
    const ur::IkSolutions sol = ur::SolveIk(CalibratedModel(), poses[i]);
    benchmark::DoNotOptimize(sol.q.data());
    benchmark::ClobberMemory();
    branches += sol.count;
    i = (i + 1) & (kNumConfigs - 1);
  }
  CheckIk(state, CalibratedModel());
  state.counters["branches"] =
      benchmark::Counter(static_cast<double>(branches), benchmark::Counter::kAvgIterations);
}

// KDL's Levenberg-Marquardt IK (ChainIkSolverPos_LMA, unit weights, to 1e-12) for one branch
// from a seed 0.01 rad per joint off q. KDL::epsilon is lowered to 1e-14 while it runs: KDL's
// rotation error is zero within epsilon (1e-6 by default) of the identity, so LMA would stop
// ~5e-7 rad short in orientation (tests/ur/ik_test.cc).
void BM_IkKdlLma(benchmark::State& state) {
  const double saved_epsilon = KDL::epsilon;
  KDL::epsilon = 1e-14;
  const KDL::Chain chain = lyapac::kdl_reference::MakeKdlChain(Model());
  Eigen::Matrix<double, 6, 1> L = Eigen::Matrix<double, 6, 1>::Ones();
  KDL::ChainIkSolverPos_LMA lma(chain, L, 1e-12, 1000, 1e-15);
  const std::vector<Matrix4d> poses = Poses(Model());
  std::vector<KDL::Frame> goals(kNumConfigs);
  std::vector<KDL::JntArray> seeds = KdlConfigurations();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> noise(-0.01, 0.01);
  for (int c = 0; c < kNumConfigs; ++c) {
    for (int r = 0; r < 3; ++r) {
      goals[c].p(r) = poses[c](r, 3);
      for (int k = 0; k < 3; ++k) goals[c].M(r, k) = poses[c](r, k);
    }
    for (int j = 0; j < kNumJoints; ++j) seeds[c](j) += noise(rng);
  }
  KDL::JntArray out(kNumJoints);
  std::size_t i = 0;
  for (auto _ : state) {
    lma.CartToJnt(seeds[i], goals[i], out);
    benchmark::DoNotOptimize(out.data.data());
    benchmark::ClobberMemory();
    i = (i + 1) & (kNumConfigs - 1);
  }
  // The same seeds after the loop: KDL finds q. A seed 0.01 rad per joint off stays in q's basin
  // away from the folds; within sine 0.05 of one the neighbouring branch is about as near (it
  // lies ~2·sine away), so those configurations are skipped.
  int far = 0;
  double worst = 0.0;
  for (int c = 0; c < kNumConfigs; ++c) {
    const Vector6d& q = Configurations()[c];
    if (FoldSine(Model(), q) < 0.05) continue;
    lma.CartToJnt(seeds[c], goals[c], out);
    worst = std::max(worst, JointDistance(out.data, q));
    ++far;
  }
  KDL::epsilon = saved_epsilon;
  CheckAtMost(state, "KDL LMA vs q (" + std::to_string(far) + " configurations)", worst, 1e-8);
}

BENCHMARK(BM_FkJacobianLyapac);
BENCHMARK(BM_FkJacobianKdl);
BENCHMARK(BM_FkLyapac);
BENCHMARK(BM_FkKdl);
BENCHMARK(BM_SolveIk);
BENCHMARK(BM_SolveIkCalibrated);
BENCHMARK(BM_IkKdlLma);

}  // namespace
}  // namespace lyapac::bench

int main(int argc, char** argv) { return lyapac::bench::Main(argc, argv); }
