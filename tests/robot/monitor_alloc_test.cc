// The runtime monitor's per-cycle path with the exact Lyapunov check allocates nothing:
// RuntimeMonitor::Update and lyapunov::OnlineLyapunov::Update (both compiled into this test with
// EIGEN_RUNTIME_NO_MALLOC, whose check is active with assertions on, i.e. in the Debug build),
// plus a counting guard on operator new and on malloc/calloc/realloc calls from every object
// linked statically (--wrap). verify/constants.cc and lyapunov.cc (SpectralNorm36, Bound21) are
// compiled in too, so Eigen checks them as well.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>

#include "controller/actor_critic.h"
#include "controller/registry.h"
#include "lyapunov/online_lyapunov.h"
#include "robot/monitor.h"
#include "scenarios/scenario.h"
#include "tests/certify/certify_test_util.h"
#include "tests/util/alloc_guard.h"
#include "verify/constants.h"
#include "verify/lyapunov.h"

namespace lyapac::robot {
namespace {

using test::g_allocs;
using test::g_counting;
using test::NoAllocScope;

TEST(MonitorAllocation, GuardCountsOperatorNewAndMalloc) {
  g_allocs = 0;
  long seen_new = 0, seen_malloc = 0;
  {
    NoAllocScope scope;
    auto* p = new int(3);
    seen_new = g_allocs;
    delete p;
  }
  // Eigen's aligned_malloc calls std::malloc: the wrap sees it (outside the scope, whose
  // Eigen check would abort a Debug build here).
  g_counting = true;
  {
    Eigen::VectorXd v(1000);
    v.setOnes();
    seen_malloc = g_allocs - seen_new;
  }
  g_counting = false;
  EXPECT_GE(seen_new, 1);
  EXPECT_GE(seen_malloc, 1);
}

TEST(MonitorAllocation, SpectralNorm36AndBound21DoNotAllocate) {
  Matrix36d A;
  A << 0.1, -0.4, 0.3, 0.2, -0.7, 0.05, 0.9, 0.2, -0.1, 0.3, 0.4, -0.6, -0.2, 0.5, 0.8, -0.3, 0.1,
      0.2;
  lyapunov::DesignConstants c;
  c.gamma = 1.0;
  c.norm_Q = 5.0;
  c.norm_R = 1.0;
  g_allocs = 0;
  double n = 0.0, b = 0.0;
  {
    NoAllocScope scope;
    n = lyapunov::SpectralNorm36(A);
    b = lyapunov::Bound21(c, 0.3, 0.2, n, 1e-4);
  }
  EXPECT_EQ(g_allocs.load(), 0);
  // It computed something: ‖A‖₂ ≥ the largest row norm.
  EXPECT_GE(n, A.rowwise().norm().maxCoeff());
  EXPECT_LT(b, 0.0);
}

// The monitor's Update with the exact check along the paper experiment's closed loop at the
// CB3 period (the actor-critic trips check (a) there, so the trip branch runs too).
TEST(MonitorAllocation, TheExactCheckUpdateDoesNotAllocate) {
  const scenarios::Scenario s = scenarios::LoadScenario(
      LYAPAC_SOURCE_DIR "/scenarios/paper-experiment.yaml", {"sample_time_s=0.008"});
  verify::ConstantsOptions co;
  co.jacobian_samples = 500;
  co.refine_starts = 1;
  co.fit_duration_s = 1.0;
  RuntimeMonitor::Options o;
  o.Q = s.common.Q;
  o.R = s.common.R;
  o.constants = verify::ComputeDesignConstants(s, co);
  o.trip_lc_bound21 = true;
  for (lyapunov::CostToGo ctg : {lyapunov::CostToGo::kCritic, lyapunov::CostToGo::kBellman}) {
    o.lyapunov.cost_to_go = ctg;
    RuntimeMonitor monitor(o);
    lyapunov::OnlineLyapunov online(*o.constants, s.common.Q, s.common.R, o.lyapunov);
    auto ctl = controller::MakeController(s, "ac");
    const auto ref = controller::MakeTrajectory(s.reference);
    const double T = s.common.sample_time_s;
    Vector6d q = s.q0;
    controller::StepOutput out;
    long allocs = 0;
    std::uint32_t all_flags = 0;
    for (int k = 0; k < 400; ++k) {
      ctl->Step(k, q, ref->Position(k * T), ref->Position((k + 1) * T), &out);
      g_allocs = 0;
      {
        NoAllocScope scope;
        all_flags |= monitor.Update(k, q, out, /*exact=*/true);
        online.Update(k, q, out);
        if (k == 200) monitor.Reset(3);  // the switch path
      }
      allocs += g_allocs;
      q += T * out.u;
    }
    EXPECT_EQ(allocs, 0) << lyapunov::ToString(ctg);
    EXPECT_GT(monitor.lyapunov_counts()->evaluated, 390);
    EXPECT_EQ(online.counts().evaluated, 399);
    EXPECT_TRUE(all_flags & kMonitorLcBound21Trip);
    if (ctg == lyapunov::CostToGo::kCritic) {
      EXPECT_TRUE(all_flags & kMonitorLcUubTrip);
    }
  }
}

// The filtered controller's path (ac-certified: ΔV outside the filter radius, the certified
// region's descent of the bisection tree, the exact check alongside) allocates nothing either.
// The small certificate's joint box is left and re-entered along the paper-sim run, so the
// region trip branch runs too.
TEST(MonitorAllocation, TheFilteredControllersUpdateDoesNotAllocate) {
  const scenarios::Scenario s =
      scenarios::LoadScenario(LYAPAC_SOURCE_DIR "/scenarios/paper-sim.yaml", {});
  verify::ConstantsOptions co;
  co.jacobian_samples = 500;
  co.refine_starts = 1;
  co.fit_duration_s = 1.0;
  RuntimeMonitor::Options o;
  o.Q = s.common.Q;
  o.R = s.common.R;
  o.constants = verify::ComputeDesignConstants(s, co);
  o.filter_radius_m = 5e-5;
  const lyapunov::Certificate cert =
      certify::Certify(certify::testing::SmallProblem(), certify::testing::SmallOptions());
  ASSERT_TRUE(cert.holds);
  o.region = std::make_shared<const lyapunov::CertifiedRegion>(cert);
  RuntimeMonitor monitor(o);
  auto ctl = controller::MakeController(s, "ac-certified");
  ASSERT_NE(ctl->lyapunov_filter(), nullptr);
  const auto ref = controller::MakeTrajectory(s.reference);
  const double T = s.common.sample_time_s;
  Vector6d q = s.q0;
  controller::StepOutput out;
  long allocs = 0;
  std::uint32_t all_flags = 0;
  for (int k = 0; k < 1500; ++k) {
    ctl->Step(k, q, ref->Position(k * T), ref->Position((k + 1) * T), &out);
    g_allocs = 0;
    {
      NoAllocScope scope;
      all_flags |= monitor.Update(k, q, out, /*exact=*/true, /*filtered=*/true);
      if (k == 700) monitor.Reset(3);
    }
    allocs += g_allocs;
    q += T * out.u;
  }
  EXPECT_EQ(allocs, 0);
  EXPECT_EQ(monitor.filter_counts().cycles, 1500);
  EXPECT_EQ(monitor.filter_counts().region_checked, 1500);
  EXPECT_GT(monitor.filter_counts().dv_outside_radius, 100);
  EXPECT_GT(monitor.lyapunov_counts()->evaluated, 1000);
  EXPECT_TRUE(all_flags & kMonitorRegionTrip);  // the start is outside the small box
}

}  // namespace
}  // namespace lyapac::robot
