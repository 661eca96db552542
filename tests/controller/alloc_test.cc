// The control step allocates nothing: Eigen's EIGEN_RUNTIME_NO_MALLOC check (active with
// assertions on, i.e. in the Debug build CI runs) plus a counting guard on operator new and on
// malloc/calloc/realloc calls from lyapac's own objects (linked with --wrap).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>

#include "controller/actor_critic.h"
#include "controller/baselines.h"
#include "controller/certified.h"
#include "controller/lyapunov_filter.h"
#include "controller/trajectory.h"
#include "tests/util/alloc_guard.h"
#include "ur/actuator.h"
#include "ur/barrier_measure.h"
#include "ur/kinematics.h"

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
  // A controller that predicts across a latency gets the reference d periods ahead.
  const int d = c->lookahead_periods();
  ReferenceAhead ahead = ReferenceAheadOf(ref, 0, d, 0.002);
  const ReferenceAhead* a = d > 0 ? &ahead : nullptr;
  ASSERT_EQ(c->Step(0, q, ref.Position(0), ref.Position(0.002), &out, a),  // warm-up
            StepStatus::kOk);
  long allocs = 0;
  {
    NoAllocScope scope;
    for (int k = 1; k < steps; ++k) {
      ahead = ReferenceAheadOf(ref, k, d, 0.002);
      c->Step(k, q, ref.Position(k * 0.002), ref.Position((k + 1) * 0.002), &out, a);
      q += 0.002 * out.u;
    }
    allocs = g_allocs;
  }
  EXPECT_EQ(allocs, 0) << c->name();
}

TEST(ControlStepAllocation, NoHeapAllocationPerStep) {
  const ur::UrModel m = ur::MakeUr10(ur::BaseFrame::kBaseLink);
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
  for (auto kind :
       {CertifiedActor::kLearning, CertifiedActor::kFeedForward, CertifiedActor::kPrior}) {
    for (int h : {6, 15}) {
      ActorCriticOptions opt;
      opt.hidden_units = h;
      opt.critic.law = CriticLaw::kCombined;
      CertifiedController c(
          m, common,
          FeedForward(FeedForwardRule::kJacobianPinv, m, *ref, 0.002, 100, Vector6d::Zero(), 1e-12),
          opt, CertifiedOptions{}, kind);
      RunSteps(&c, *ref, 50);
    }
    // Behind a latency (ur-e-series): the prediction's kinematics and the commands in flight.
    // With the null-space term (its eigen-solver and Hessian contraction on fixed-size storage).
    CertifiedOptions latent;
    latent.filter.actuator = ur::ActuatorPreset("ur-e-series");
    latent.filter.command_accel_rad_s2 = 10.0;
    latent.nullspace_sigma_gain = 1.0;
    // And a trained correction whose gate is open on every step (its 55 features and 6 × 55
    // product on fixed-size storage).
    auto correction = std::make_shared<TrainedCorrection>();
    correction->gate_low_m = 0.0;
    correction->gate_high_m = 1e-12;
    correction->A.setConstant(1e-6);
    latent.correction = correction;
    // And the singularity barrier (h and ∇h at q̂, the search on λ where it binds).
    latent.filter.barrier.enabled = true;
    latent.filter.barrier.h_min = 1e-3;
    latent.filter.barrier.hessian_bound = 20.0;
    ActorCriticOptions opt;
    opt.critic.law = CriticLaw::kCombined;
    CertifiedController c(
        m, common,
        FeedForward(FeedForwardRule::kJacobianPinv, m, *ref, 0.002, 100, Vector6d::Zero(), 1e-12),
        opt, latent, kind);
    ASSERT_EQ(c.lookahead_periods(), 1);
    RunSteps(&c, *ref, 50);
  }
}

TEST(ControlStepAllocation, LyapunovFilterBranchesDoNotAllocate) {
  // Each branch of the filter: the actor's command kept, box projection, the binding decrease
  // constraint (the root search on μ) and the infeasible phase-I point.
  const ur::UrModel m = ur::MakeUr10();
  const LyapunovFilter filter(m, 0.002, 10.0 * Matrix3d::Identity(), 0.1 * Matrix6d::Identity(),
                              LyapunovFilterOptions{});
  Matrix36d J;
  J << 0.1, -0.6, -0.3, 0.0, 0.1, 0.0,  //
      1.1, 0.0, 0.0, 0.0, 0.0, 0.1,     //
      0.0, 1.0, 0.5, 0.1, 0.0, 0.0;
  const Vector3d e(0.2, -0.1, 0.05);
  const Vector3d G(1e-4, 0.0, 0.0);
  Vector6d u_keep_storage = Vector6d::Zero();
  {
    Matrix63d Jp = J.transpose() * (J * J.transpose()).inverse();
    u_keep_storage = Jp * (G + 0.5 * e) / 0.002;
    u_keep_storage = u_keep_storage.cwiseMax(-m.qd_max_rad_s).cwiseMin(m.qd_max_rad_s);
  }
  const Vector6d u_keep = u_keep_storage;
  const Vector6d u_zero = Vector6d::Zero();
  const Vector6d u_big = Vector6d::Constant(50.0);
  LyapunovFilterResult out;
  long allocs = 0;
  std::uint32_t seen = 0;
  {
    NoAllocScope scope;
    for (const Vector6d* u : {&u_keep, &u_zero, &u_big}) {
      filter.Filter(*u, e, G, J, &out);
      seen |= out.flags;
    }
    filter.Filter(u_zero, Vector3d(1.5, 0.0, 0.0), Vector3d(0.01, 0.0, 0.0), J, &out);
    seen |= out.flags;
    allocs = g_allocs;
  }
  EXPECT_EQ(allocs, 0);
  EXPECT_TRUE(seen & kFilterConstraint);
  EXPECT_TRUE(seen & kFilterInfeasible);
}

TEST(ControlStepAllocation, TheBarriersBranchesDoNotAllocate) {
  // The barrier binding (the search on λ around the decrease's solve), out of reach (its
  // maximiser sent) and in conflict with the decrease.
  const ur::UrModel m = ur::MakeUr10();
  ur::Ur10Data d(m);
  Vector6d q;
  q << 0.3, -1.0, -1.2, 0.6, -0.8, 0.0;
  ur::ComputeKinematics(m, q, &d);
  BarrierState state;
  state.h = ur::BarrierMeasure(d, &state.grad);
  const Matrix36d J = d.J_position;
  const auto options = [&](double h_min, double gamma) {
    LyapunovFilterOptions o;
    o.barrier.enabled = true;
    o.barrier.h_min = h_min;
    o.barrier.gamma = gamma;
    o.barrier.hessian_bound = 20.0;
    return o;
  };
  const LyapunovFilter binding(m, 0.002, Matrix3d::Identity(), Matrix6d::Identity(),
                               options(state.h * 0.99, 0.2));
  const LyapunovFilter out_of_reach(m, 0.002, Matrix3d::Identity(), Matrix6d::Identity(),
                                    options(state.h * 1.5, 1.0));
  const Vector6d v_b =
      (state.grad / (20.0 * 0.002)).cwiseMax(-m.qd_max_rad_s).cwiseMin(m.qd_max_rad_s);
  const double b_max = 0.002 * state.grad.dot(v_b) - 0.5 * 20.0 * 4e-6 * v_b.squaredNorm();
  const LyapunovFilter conflict(m, 0.002, Matrix3d::Identity(), Matrix6d::Identity(),
                                options(state.h + 0.9 * b_max, 1.0));
  const Vector6d u_down = -m.qd_max_rad_s.cwiseProduct(state.grad.cwiseSign());
  const Vector3d e_away = -0.5 * (J * v_b).normalized();
  LyapunovFilterResult out;
  long allocs = 0;
  std::uint32_t seen = 0;
  {
    NoAllocScope scope;
    binding.Filter(u_down, Vector3d(0.01, 0.0, 0.0), Vector3d::Zero(), J, &out, nullptr, &state);
    seen |= out.flags;
    out_of_reach.Filter(u_down, Vector3d(0.01, 0.0, 0.0), Vector3d::Zero(), J, &out, nullptr,
                        &state);
    seen |= out.flags;
    conflict.Filter(Vector6d::Zero(), e_away, Vector3d::Zero(), J, &out, nullptr, &state);
    seen |= out.flags;
    allocs = g_allocs;
  }
  EXPECT_EQ(allocs, 0);
  EXPECT_TRUE(seen & kFilterBarrierActive);
  EXPECT_TRUE(seen & kFilterBarrierInfeasible);
  EXPECT_TRUE(seen & kFilterBarrierConflict);
}

}  // namespace
}  // namespace lyapac::controller
