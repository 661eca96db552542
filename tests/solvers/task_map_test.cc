#include "solvers/task_map.h"

#include <gtest/gtest.h>

#include <array>
#include <numbers>
#include <random>
#include <thread>
#include <vector>

#include "tests/util/eigen_compare.h"
#include "ur/calibration.h"
#include "ur/fk_hessian.h"
#include "ur/kinematics.h"
#include "ur/model.h"

namespace lyapac::solvers {
namespace {

using lyapac::testing::MatricesNear;

// The kinematics a map must return, from a fresh Ur10Data (no scratch involved).
struct Reference {
  Vector3d x;
  Matrix36d J;
  std::array<Matrix6d, kTaskDim> H;
};
Reference Fresh(const ur::UrModel& model, const Vector6d& q) {
  ur::Ur10Data data(model);
  ur::ComputeKinematics(model, q, &data);
  Reference r{data.p_BE, data.J_position, {}};
  ur::ComputePositionHessian(data, &r.H);
  return r;
}

Vector6d RandomQ(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  Vector6d q;
  for (int i = 0; i < 6; ++i) q[i] = u(*rng);
  return q;
}

// Ur10TaskMap forms Σ_a w_a ∂²f_a/∂q², w = A (f(q) − b), without the tensor; TaskMap's default
// contracts the tensor. Same products summed in another order: a few ulps of |w|·L, with
// |w| ≤ ‖A‖ (reach + |b|) ≈ 10 and L ≈ 1.4 m; 1e-13 leaves a factor of ten over 1e-14.
TEST(Ur10TaskMap, WeightedHessianIsTheContractionOfTheTensor) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> c(-2.0, 2.0);
  for (const ur::UrModel& model : {ur::MakeUr10(), ur::MakeUr10e()}) {
    const Ur10TaskMap map(model);
    for (int trial = 0; trial < 100; ++trial) {
      const Vector6d q = RandomQ(&rng);
      Matrix3d A;
      Vector3d b;
      for (int i = 0; i < 3; ++i) {
        b[i] = c(rng);
        for (int j = 0; j < 3; ++j) A(i, j) = c(rng);
      }
      Vector3d x;
      Matrix36d J;
      Matrix6d H_w;
      map.EvaluateWeightedSecondOrder(q, A, b, &x, &J, &H_w);
      const Reference ref = Fresh(model, q);
      const Vector3d w = A * (ref.x - b);
      Matrix6d contraction = Matrix6d::Zero();
      for (int a = 0; a < kTaskDim; ++a) contraction += w[a] * ref.H[a];
      ASSERT_TRUE(MatricesNear(x, ref.x, 0.0)) << "trial " << trial;
      ASSERT_TRUE(MatricesNear(J, ref.J, 0.0)) << "trial " << trial;
      ASSERT_TRUE(MatricesNear(H_w, contraction, 1e-13)) << "trial " << trial;
    }
  }
}

// Each thread keeps one kinematics scratch and re-initialises it when another map is called:
// maps of different arms called alternately on one thread, and on several threads at once,
// return exactly what a fresh evaluation returns (bit-identical: the same calls). Two of the
// maps are calibrated chains (ur_description form), whose scratch carries joint origins that a
// nominal map's scratch does not: a scratch left over from another map gives another arm.
TEST(Ur10TaskMap, AlternatingMapsAndThreadsGetTheirOwnKinematics) {
  const ur::UrModel ur10e = ur::MakeUr10e(), ur5e = ur::ModelByName("ur5e");
  const std::vector<ur::UrModel> models = {
      ur::MakeUr10(), ur::ApplyCalibration(ur10e, ur::CalibrationFromDh(ur10e)),
      ur::ApplyCalibration(ur5e, ur::CalibrationFromDh(ur5e))};
  std::vector<Ur10TaskMap> maps;
  for (const ur::UrModel& m : models) maps.emplace_back(m);
  auto check = [&](unsigned seed, int* failures) {
    std::mt19937_64 rng(seed);
    for (int trial = 0; trial < 200; ++trial) {
      const int i = trial % static_cast<int>(maps.size());
      const Vector6d q = RandomQ(&rng);
      Vector3d x;
      Matrix36d J;
      std::array<Matrix6d, kTaskDim> H;
      maps[i].EvaluateSecondOrder(q, &x, &J, &H);
      const Reference ref = Fresh(models[i], q);
      if (x != ref.x || J != ref.J) ++*failures;
      for (int a = 0; a < kTaskDim; ++a) {
        if (H[a] != ref.H[a]) ++*failures;
      }
    }
  };
  int one_thread = 0;
  check(1, &one_thread);
  EXPECT_EQ(one_thread, 0);
  std::array<int, 2> per_thread{0, 0};
  std::thread t0(check, 2u, &per_thread[0]), t1(check, 3u, &per_thread[1]);
  t0.join();
  t1.join();
  EXPECT_EQ(per_thread[0], 0);
  EXPECT_EQ(per_thread[1], 0);
}

}  // namespace
}  // namespace lyapac::solvers
