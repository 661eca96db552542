// Forward kinematics, Jacobians and inverse kinematics allocate nothing, for nominal and calibrated
// models: Eigen's EIGEN_RUNTIME_NO_MALLOC check (Debug) plus the counting guard on operator new
// and malloc.
#include <gtest/gtest.h>

#include "tests/util/alloc_guard.h"
#include "ur/calibration.h"
#include "ur/ik.h"
#include "ur/kinematics.h"

namespace lyapac::ur {
namespace {

using test::g_allocs;
using test::NoAllocScope;

TEST(Ur10KinematicsAllocation, GuardDetectsAnAllocation) {
  long seen = 0;
  {
    NoAllocScope scope;
    auto* p = new int(3);
    seen = g_allocs;
    delete p;
  }
  EXPECT_GE(seen, 1);
}

TEST(Ur10KinematicsAllocation, KinematicsAllocateNothing) {
  for (ModelType t : AllModelTypes()) {
    const UrModel nominal = MakeModel(t, BaseFrame::kBaseLink);
    const UrModel calibrated = ApplyCalibration(nominal, CalibrationFromDh(nominal));
    for (const UrModel* m : {&nominal, &calibrated}) {
      Ur10Data data(*m);
      Vector6d q;
      q << 0.1, -1.2, 1.3, -1.6, -1.57, 0.3;
      long allocs = 0;
      {
        NoAllocScope scope;
        for (int k = 0; k < 100; ++k) {
          q[0] += 1e-3;
          ComputeForwardKinematics(*m, q, &data);
          ComputeKinematics(*m, q, &data);
        }
        allocs = g_allocs;
      }
      EXPECT_EQ(allocs, 0) << ToString(t) << (m->is_calibrated() ? " calibrated" : " nominal");
    }
  }
}

TEST(Ur10KinematicsAllocation, InverseKinematicsAllocatesNothing) {
  for (ModelType t : AllModelTypes()) {
    const UrModel nominal = MakeModel(t, BaseFrame::kBaseLink);
    // A calibration 1 mm / 1 mrad off the nominal chain, so the refinement's Newton steps run.
    Calibration calibration = CalibrationFromDh(nominal);
    for (JointOrigin& o : calibration.joints) {
      o.xyz_m += Vector3d(1e-3, -1e-3, 1e-3);
      o.rpy_rad += Vector3d(-1e-3, 1e-3, 1e-3);
    }
    const UrModel calibrated = ApplyCalibration(nominal, calibration);
    for (const UrModel* m : {&nominal, &calibrated}) {
      Ur10Data data(*m);
      Vector6d q;
      q << 0.1, -1.2, 1.3, -1.6, -1.57, 0.3;
      Matrix4d T[2];
      ComputeForwardKinematics(*m, q, &data);
      T[0] = TcpTransform(data);
      q[4] = 0.0;  // a wrist-singular pose takes the other path of q6
      ComputeForwardKinematics(*m, q, &data);
      T[1] = TcpTransform(data);
      int count = 0, newton_steps = 0;
      long allocs = 0;
      {
        NoAllocScope scope;
        for (int k = 0; k < 10; ++k) {
          const IkSolutions sol = SolveIk(*m, T[k % 2]);
          count += sol.count;
          for (int steps : sol.refine_iterations) newton_steps += steps;
          IkSolutions shifted = sol;
          ShiftToSeed(*m, q, &shifted);
          const IkNearest n = NearestBranch(*m, T[k % 2], q);
          count += n.valid;
          count += BranchIndex(BranchOf(*m, n.q)) >= 0;
        }
        allocs = g_allocs;
      }
      EXPECT_EQ(allocs, 0) << ToString(t) << (m->is_calibrated() ? " calibrated" : " nominal");
      EXPECT_GT(count, 10) << ToString(t);
      EXPECT_EQ(newton_steps > 0, m->is_calibrated()) << ToString(t);
    }
  }
}

}  // namespace
}  // namespace lyapac::ur
