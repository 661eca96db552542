// The robot loop's tick does not allocate: the heap allocations made on the loop's thread
// over a whole run do not grow with the number of cycles (start-up and shut-down allocate a
// fixed amount; a per-cycle allocation would show as a difference of hundreds), with CLIK and
// with the actor-critic under the exact Lyapunov check (the Eigen-level check of that path is
// robot_monitor_alloc_test).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include "robot/control_loop.h"
#include "scenarios/scenario.h"
#include "tests/certify/certify_test_util.h"
#include "tests/robot/loop_test_support.h"
#include "verify/constants.h"

namespace {
thread_local bool t_counting = false;
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  if (t_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace lyapac::robot {
namespace {

// With `exact`, the actor-critic runs with the exact Lyapunov check (design constants given)
// and the monitor computing but not acting (action off), so every cycle takes the new path.
// With `certified` too, the controller is ac-certified and the monitor also runs the filter's
// checks with a certified region (a small certificate's, which the run leaves: every branch).
// The certified run starts inside that certificate's joint box (a start outside is refused
// before any command, EndReason::kStartOutsideRegion), with ‖e‖ beyond its E.
long AllocationsOfARun(double duration_s, int* num_cycles, bool exact = false,
                       bool certified = false) {
  const std::string name = certified ? "ac-certified" : exact ? "ac" : "clik";
  std::vector<std::string> overrides = {"sample_time_s=0.008",
                                        "duration_s=" + std::to_string(duration_s),
                                        "controller=" + name,
                                        "plant.actuator=ideal",
                                        "ac_certified.command_accel_rad_s2=2",
                                        "ac_certified.ball_radius_m=2e-3"};
  if (certified) {
    overrides.push_back("initial_joint_positions_rad=[2.0943951023931953,-1.675,1.1,0.7,-0.9,0]");
  }
  testing::LoopRig rig = testing::LockstepRigFor(
      scenarios::LoadScenario(LYAPAC_SOURCE_DIR "/scenarios/paper-experiment.yaml", overrides),
      125.0);
  const scenarios::Scenario& s = rig.scenario;
  auto ctl = rig.Controller(name);
  LoopOptions& lo = rig.options;
  lo.duration_s = duration_s;
  if (exact) {
    verify::ConstantsOptions co;
    co.jacobian_samples = 500;
    co.refine_starts = 1;
    co.fit_duration_s = 1.0;
    lo.monitor.constants = verify::ComputeDesignConstants(s, co);
    lo.monitor.R = s.common.R;
    lo.monitor.trip_lc_bound21 = true;
    lo.monitor.action = MonitorAction::kOff;
  }
  if (certified) {
    lo.monitor.region = std::make_shared<const lyapunov::CertifiedRegion>(
        certify::Certify(certify::testing::SmallProblem(), certify::testing::SmallOptions()));
  }
  ControlLoop loop = rig.Loop(ctl.get());
  std::vector<controller::StepRecord> steps;
  std::vector<CycleRecord> cycles;
  long before = 0, after = 0;
  LoopSummary sum;
  std::thread t([&] {
    before = g_allocations.load();
    t_counting = true;
    sum = loop.Run(nullptr, &steps, &cycles);
    t_counting = false;
    after = g_allocations.load();
  });
  t.join();
  EXPECT_EQ(sum.end_reason, EndReason::kCompleted) << sum.message;
  EXPECT_TRUE(sum.robot_messages.empty());
  EXPECT_EQ(sum.lyapunov_check, exact);
  if (exact) {
    EXPECT_GT(sum.lyapunov_counts.evaluated, sum.cycles / 2);
  }
  EXPECT_EQ(sum.filter_check, certified);
  EXPECT_EQ(sum.region_check, certified);
  if (certified) {
    EXPECT_EQ(sum.filter_counts.region_checked, sum.cycles);
  }
  *num_cycles = sum.cycles;
  return after - before;
}

TEST(ControlLoopAllocations, TheTickDoesNotAllocate) {
  int short_cycles = 0, long_cycles = 0;
  const long short_run = AllocationsOfARun(1.0, &short_cycles);
  const long long_run = AllocationsOfARun(2.0, &long_cycles);
  ASSERT_GT(long_cycles - short_cycles, 100);
  // Start-up and shut-down allocate the same in both runs; event paths (a receive that waited
  // past its slice writes a reason string, for one) may add a few. One allocation per cycle
  // would add at least long_cycles - short_cycles (> 100).
  EXPECT_LE(std::abs(long_run - short_run), 8)
      << "allocations: " << short_run << " in " << short_cycles << " cycles vs " << long_run
      << " in " << long_cycles;
}

TEST(ControlLoopAllocations, TheTickWithTheExactLyapunovCheckDoesNotAllocate) {
  int short_cycles = 0, long_cycles = 0;
  const long short_run = AllocationsOfARun(1.0, &short_cycles, /*exact=*/true);
  const long long_run = AllocationsOfARun(2.0, &long_cycles, /*exact=*/true);
  ASSERT_GT(long_cycles - short_cycles, 100);
  EXPECT_LE(std::abs(long_run - short_run), 8)
      << "allocations: " << short_run << " in " << short_cycles << " cycles vs " << long_run
      << " in " << long_cycles;
}

TEST(ControlLoopAllocations, TheTickWithTheLyapunovFilterChecksDoesNotAllocate) {
  int short_cycles = 0, long_cycles = 0;
  const long short_run = AllocationsOfARun(1.0, &short_cycles, true, /*certified=*/true);
  const long long_run = AllocationsOfARun(2.0, &long_cycles, true, /*certified=*/true);
  ASSERT_GT(long_cycles - short_cycles, 100);
  EXPECT_LE(std::abs(long_run - short_run), 8)
      << "allocations: " << short_run << " in " << short_cycles << " cycles vs " << long_run
      << " in " << long_cycles;
}

}  // namespace
}  // namespace lyapac::robot
