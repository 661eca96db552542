// The control step allocates nothing: Eigen's EIGEN_RUNTIME_NO_MALLOC check (active with
// assertions on, i.e. in the Debug build CI runs) plus a counting guard on operator new and on
// malloc/calloc/realloc calls from lyapac's own objects (linked with --wrap).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "controller/actor_critic.h"
#include "controller/baselines.h"
#include "controller/trajectory.h"
#include "tests/util/alloc_guard.h"

namespace lyapac::controller {
namespace {

using test::g_allocs;
using test::g_counting;
using test::NoAllocScope;

TEST(ControlStepAllocation, GuardDetectsAnAllocation) {
  // The guard itself must be able to fail.
  long seen = 0;
  {
    NoAllocScope scope;
    auto* p = new int(3);
    seen = g_allocs;
    delete p;
  }
  EXPECT_GE(seen, 1);
}

TEST(ControlStepAllocation, GuardCountsEigenHeapAllocations) {
  // Eigen's aligned_malloc calls std::malloc from this object: the wrap sees it.
  long seen = 0;
  g_allocs = 0;
  g_counting = true;
  {
    Eigen::VectorXd v(1000);
    v.setOnes();
    seen = g_allocs;
  }
  g_counting = false;
  EXPECT_GE(seen, 1);
}

void RunSteps(KinematicController* c, const Trajectory& ref, int steps) {
  Vector6d q = Vector6d::Zero();
  q << 0.1, -1.0, 1.2, -0.3, 1.2, 0.0;
  StepOutput out;
  c->Step(0, q, ref.Position(0), ref.Position(0.002), &out);  // warm-up outside the scope
  long allocs = 0;
  {
    NoAllocScope scope;
    for (int k = 1; k < steps; ++k) {
      c->Step(k, q, ref.Position(k * 0.002), ref.Position((k + 1) * 0.002), &out);
      q += 0.002 * out.u;
    }
    allocs = g_allocs;
  }
  EXPECT_EQ(allocs, 0) << c->name();
}

TEST(ControlStepAllocation, NoHeapAllocationPerStep) {
  const ur10::Ur10Model m = ur10::MakeUr10(ur10::BaseFrame::kBaseLink);
  const auto ref = MakeTrajectory(TrajectoryOptions{});
  CommonOptions common;
  for (auto rule : {FeedForwardRule::kJacobianPinv, FeedForwardRule::kPreviousJacobian,
                    FeedForwardRule::kZero}) {
    for (auto law : {CriticLaw::kLyapunov, CriticLaw::kGradient, CriticLaw::kCombined}) {
      for (auto real : {LyapunovRealization::kJoint, LyapunovRealization::kPerLayer}) {
        for (int h : {6, 15, 128}) {
          ActorCriticOptions opt;
          opt.hidden_units = h;
          opt.critic.law = law;
          opt.critic.realization = real;
          ActorCriticController ac(
              m, common, FeedForward(rule, m, *ref, 0.002, 100, Vector6d::Zero(), 1e-12), opt);
          RunSteps(&ac, *ref, 50);
        }
      }
    }
  }
  ClikController clik(
      m, common,
      FeedForward(FeedForwardRule::kJacobianPinv, m, *ref, 0.002, 100, Vector6d::Zero(), 1e-12),
      ClikOptions{});
  RunSteps(&clik, *ref, 50);
  DlsController dls(
      m, common,
      FeedForward(FeedForwardRule::kJacobianPinv, m, *ref, 0.002, 100, Vector6d::Zero(), 1e-12),
      DlsOptions{});
  RunSteps(&dls, *ref, 50);
}

}  // namespace
}  // namespace lyapac::controller
