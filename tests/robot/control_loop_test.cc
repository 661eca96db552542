#include "robot/control_loop.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <random>
#include <thread>

#include "controller/registry.h"
#include "lyapunov/online_lyapunov.h"
#include "robot/realtime.h"
#include "scenarios/scenario.h"
#include "tests/robot/loop_test_support.h"
#include "tests/ur_sim/test_support.h"
#include "ur/actuator.h"
#include "ur_io/script/script.h"
#include "ur_sim/ur_sim.h"
#include "verify/constants.h"

namespace lyapac::robot {
namespace {

using controller::StepRecord;
using testing::Experiment;
using testing::ExperimentRig;
using testing::kExperiment;
using testing::LoopRig;
using testing::LoopRun;
using testing::RigFor;
using testing::RigWithoutSim;

// Script lines of a kind in the simulator's log.
int CountLines(const ur_sim::UrSim& sim, const char* prefix) {
  int n = 0;
  for (const auto& e : sim.script_log()) n += e.line.rfind(prefix, 0) == 0;
  return n;
}

bool LastLineIsStop(const ur_sim::UrSim& sim) {
  auto log = sim.script_log();
  return !log.empty() && log.back().line.rfind("stopj(", 0) == 0;
}

struct Comparison {
  double max_abs_diff_m = 0.0;              ///< max over matched steps of | |e_ur| - |e_offline| |
  double max_diff_after_transient_m = 0.0;  ///< the same after t >= 2 s
  int matched = 0;
};

Comparison Compare(const std::vector<StepRecord>& ur, const std::vector<StepRecord>& off,
                   double T) {
  Comparison c;
  for (const StepRecord& r : ur) {
    std::size_t k = static_cast<std::size_t>(std::llround(r.t / T));
    if (k >= off.size()) continue;
    double d = std::abs(r.e_norm - off[k].e_norm);
    c.max_abs_diff_m = std::max(c.max_abs_diff_m, d);
    if (r.t >= 2.0) c.max_diff_after_transient_m = std::max(c.max_diff_after_transient_m, d);
    ++c.matched;
  }
  return c;
}

// End to end over loopback: run-ur's loop drives the simulator through the paper's experiment
// scenario and its error trajectory matches the offline simulation of the same scenario at
// the same T. Once a command is reached, the simulator integrates q exactly like the offline
// plant (eq. 1); it differs in two ways, and the tolerances follow from them:
// - speedj ramps each command at a: a joint asked to jump from rest to v lags the ideal plant
//   by v^2 / (2a) of travel, at most pi^2 / (2a) (0.123 rad at URCL's a = 40 rad/s^2). In task
//   space that is at most lambda_J * pi^2 / (2a), lambda_J <= 1.4 m the largest |J| of the UR10
//   (its reach is 1.3 m): the whole-run tolerance on | |e_ur| - |e_offline| |.
// - a command that reaches the simulator after its next tick, or a coalesced package, makes
//   one period differ; CLIK's feedback removes it within a few periods. After the transient
//   (t >= 2 s) the tolerance is 1 mm for CLIK. The AC controller learns from every step, so
//   a perturbed step changes its later weights: 1 cm (0.8 % of its 1.25 m error) for AC.
// - a stall of the host of g seconds of robot time (seen as a jump of k) lets the reference,
//   or during the transient the arm, move on by v * g: both tolerances grow by that much for
//   the largest gap of the run (v_ref after the transient, the offline run's largest tool
//   speed v_arm during it). On an idle host g = 0.
// The scenario's AC controller runs with the monitor off so both runs use one controller
// throughout (with the monitor on it hands over to CLIK: tested below).
void EndToEnd(double rate_hz, const std::string& controller_name, double accel_rad_s2,
              double after_transient_tol_m) {
  const double T = 1.0 / rate_hz;
  const double lambda_j_max_m = 1.4;
  const double ramp_tol_m = lambda_j_max_m * M_PI * M_PI / (2.0 * accel_rad_s2) + 0.001;
  scenarios::Scenario s = Experiment(rate_hz, 6.0);
  auto off_ctl = controller::MakeController(s, controller_name);
  auto ref = controller::MakeTrajectory(s.reference);
  controller::SimulationOptions so;
  so.duration_s = s.duration_s;
  so.q0 = s.q0;
  controller::SimulationResult off = controller::Simulate(*ref, off_ctl.get(), so);

  // The simulated clock: the loop acts on every package, as offline, however loaded the host.
  LoopRig rig = testing::LockstepRigFor(s, rate_hz);
  auto ctl = rig.Controller(controller_name);
  rig.options.monitor.action = MonitorAction::kOff;
  rig.options.speedj_accel_rad_s2 = accel_rad_s2;
  const LoopRun run = rig.RunRealtime(ctl.get());
  const LoopSummary& sum = run.sum;
  const std::vector<StepRecord>& steps = run.steps;
  EXPECT_EQ(sum.end_reason, EndReason::kCompleted) << sum.message;
  EXPECT_TRUE(sum.stop_sent) << sum.stop_detail;
  EXPECT_TRUE(LastLineIsStop(*rig.sim));
  EXPECT_EQ(rig.sim->stats().protective_stops, 0);
  ASSERT_GT(steps.size(), off.steps.size() * 3 / 4) << "too many cycles lost";
  Comparison c = Compare(steps, off.steps, T);
  // A stall of the host (or coalesced packages) of g seconds of robot time lets the reference
  // run ahead of the arm by at most v_ref * g (speedj's t expires and the arm stops): the
  // after-transient tolerance grows by that much for the largest gap this run saw.
  double max_gap_s = 0.0;
  for (std::size_t i = 1; i < steps.size(); ++i) {
    max_gap_s = std::max(max_gap_s, steps[i].t - steps[i - 1].t - T);
  }
  double v_ref = 0.0;
  for (int k = 0; k < static_cast<int>(off.steps.size()); ++k) {
    v_ref = std::max(v_ref, (ref->Position((k + 1) * T) - ref->Position(k * T)).norm() / T);
  }
  // During the transient the arm itself moves fast: a gap there costs up to v_arm * g, with
  // v_arm the largest tool speed of the offline run.
  double v_arm = 0.0;
  for (std::size_t k = 1; k < off.steps.size(); ++k) {
    v_arm = std::max(v_arm, (off.steps[k].x - off.steps[k - 1].x).norm() / T);
  }
  const double stall_tol_m = after_transient_tol_m + v_ref * max_gap_s;
  EXPECT_LT(c.max_abs_diff_m, ramp_tol_m + v_arm * max_gap_s)
      << "largest robot-time gap between cycles " << max_gap_s * 1e3 << " ms, v_arm " << v_arm;
  EXPECT_LT(c.max_diff_after_transient_m, stall_tol_m)
      << "largest robot-time gap between cycles " << max_gap_s * 1e3 << " ms";
  const controller::SimulationSummary us = controller::Summarize(steps, s.model, T);
  std::printf(
      "[e2e %s %g Hz a=%g] cycles %d/%zu, final |e| ur %.4f mm vs offline %.4f mm, "
      "rms(last 20%%) ur %.4f vs %.4f mm, max | |e_ur|-|e_off| | %.3f mm (tol %.1f), gap %.0f ms, "
      "t >= 2 s: %.4f mm (tol %.2f), latency p50 %.3f p99 %.3f max %.3f ms, late %d, "
      "skipped %d\n",
      controller_name.c_str(), rate_hz, accel_rad_s2, sum.cycles, off.steps.size(),
      us.final_error_m * 1e3, off.summary.final_error_m * 1e3, us.rms_error_m * 1e3,
      off.summary.rms_error_m * 1e3, c.max_abs_diff_m * 1e3, (ramp_tol_m + v_arm * max_gap_s) * 1e3,
      max_gap_s * 1e3, c.max_diff_after_transient_m * 1e3, stall_tol_m * 1e3, sum.latency_p50_ms,
      sum.latency_p99_ms, sum.latency_max_ms, sum.late_cycles, sum.skipped_packages);
}

TEST(ControlLoopEndToEnd, ClikMatchesTheOfflineSimulationAt125Hz) {
  EndToEnd(125.0, "clik", 40.0, 0.001);
}
TEST(ControlLoopEndToEnd, ClikMatchesTheOfflineSimulationAt500Hz) {
  EndToEnd(500.0, "clik", 40.0, 0.001);
}
// With a steep ramp the transient matches too (tolerance 6.9 mm + 1 mm at a = 1000 rad/s^2).
TEST(ControlLoopEndToEnd, ClikWithASteepRampMatchesThroughTheTransient) {
  EndToEnd(125.0, "clik", 1000.0, 0.001);
}
TEST(ControlLoopEndToEnd, ActorCriticMatchesTheOfflineSimulationAt125Hz) {
  EndToEnd(125.0, "ac", 40.0, 0.01);
}
TEST(ControlLoopEndToEnd, ActorCriticMatchesTheOfflineSimulationAt500Hz) {
  EndToEnd(500.0, "ac", 40.0, 0.01);
}

// With the monitor on, the scenario's AC controller (which does not reduce the error in this
// scenario: offline its |e| stays near 1.25 m) trips the Lyapunov check and CLIK takes over.
TEST(ControlLoopEndToEnd, MonitorHandsTheExperimentOverToClikWhenTheLyapunovCheckFails) {
  LoopRig rig = testing::LockstepExperimentRig(125.0, 6.0);
  auto ctl = rig.Controller();
  auto clik = rig.Controller("clik");
  const LoopRun run = rig.RunRealtime(ctl.get(), clik.get());
  const LoopSummary& sum = run.sum;
  const std::vector<StepRecord>& steps = run.steps;
  EXPECT_EQ(sum.end_reason, EndReason::kCompleted) << sum.message;
  std::printf("[monitor] fallback engaged %d at step %d (%s), final |e| %.4f mm\n",
              sum.fallback_engaged, sum.fallback_step, sum.fallback_reason.c_str(),
              steps.back().e_norm * 1e3);
  if (sum.fallback_engaged) {
    EXPECT_EQ(sum.active_controller, "clik");
    EXPECT_LT(steps.back().e_norm, 0.01);
  } else {
    // The controller kept V decreasing outside the UUB ball: nothing to hand over.
    EXPECT_EQ(sum.monitor_flagged_cycles, 0);
  }
}

lyapunov::DesignConstants QuickConstants(const scenarios::Scenario& s) {
  verify::ConstantsOptions co;
  co.jacobian_samples = 500;
  co.refine_starts = 1;
  co.fit_duration_s = 1.0;
  return verify::ComputeDesignConstants(s, co);
}

// With design constants the monitor evaluates the exact ΔL_c while the AC runs; on the
// experiment it trips check (a) (ΔL_c ≥ 0 outside the UUB set of eq. 22), before the measured
// ΔV check would, and CLIK takes over. The switch is in the faults with the check's name.
TEST(ControlLoopEndToEnd, TheExactLyapunovCheckHandsTheExperimentOverToClik) {
  LoopRig rig = testing::LockstepExperimentRig(125.0, 4.0);
  const scenarios::Scenario& s = rig.scenario;
  auto ctl = rig.Controller();
  auto clik = rig.Controller("clik");
  LoopOptions& lo = rig.options;
  lo.monitor.constants = QuickConstants(s);
  lo.monitor.R = s.common.R;
  const LoopRun run = rig.RunRealtime(ctl.get(), clik.get());
  const LoopSummary& sum = run.sum;
  const std::vector<StepRecord>& steps = run.steps;
  const std::vector<CycleRecord>& cycles = run.cycles;
  EXPECT_EQ(sum.end_reason, EndReason::kCompleted) << sum.message;
  ASSERT_TRUE(sum.lyapunov_check);
  ASSERT_TRUE(sum.fallback_engaged);
  std::printf(
      "[exact monitor] fallback at step %d (%s), evaluated %ld, dL>=0 outside UUB %ld, "
      "(21) violated %ld, worst margin %.4g at step %d\n",
      sum.fallback_step, sum.fallback_reason.c_str(), sum.lyapunov_counts.evaluated,
      sum.lyapunov_counts.not_decreasing_outside_uub, sum.lyapunov_counts.bound21_violated,
      sum.lyapunov_counts.worst_margin, sum.lyapunov_counts.worst_margin_step);
  EXPECT_TRUE(sum.fallback_flags & kMonitorLcUubTrip);
  EXPECT_FALSE(sum.fallback_flags & kMonitorLyapunovTrip);
  EXPECT_NE(sum.fallback_reason.find("eq. 22"), std::string::npos) << sum.fallback_reason;
  ASSERT_FALSE(sum.faults.empty());
  EXPECT_NE(sum.faults[0].find("lc_uub_trip"), std::string::npos) << sum.faults[0];
  EXPECT_NE(sum.faults[0].find("switched from ac to clik"), std::string::npos) << sum.faults[0];
  EXPECT_EQ(sum.active_controller, "clik");
  EXPECT_GE(sum.lyapunov_counts.not_decreasing_outside_uub, lo.monitor.max_increase_steps);
  EXPECT_LT(steps.back().e_norm, 0.01);
  // The per-cycle records carry the differences until the switch, and none after it.
  int evaluated = 0;
  for (std::size_t i = 0; i < cycles.size(); ++i) {
    if (cycles[i].lc_flags & lyapunov::kLcEvaluated) {
      ++evaluated;
      EXPECT_TRUE(std::isfinite(cycles[i].lc_delta) && std::isfinite(cycles[i].lc_bound21));
      EXPECT_LE(steps[i].t, sum.fallback_step * s.common.sample_time_s + 1e-9);
    } else {
      EXPECT_TRUE(std::isnan(cycles[i].lc_delta));
    }
  }
  EXPECT_EQ(evaluated, sum.lyapunov_counts.evaluated);
}

TEST(ControlLoop, RejectsDesignConstantsOfAnotherController) {
  LoopRig rig = RigWithoutSim(Experiment(125.0, 1.0));
  const scenarios::Scenario& s = rig.scenario;
  auto ctl = rig.Controller();
  LoopOptions& lo = rig.options;
  lo.monitor.R = s.common.R;
  // The constants of the same scenario at T = 2 ms (K_J, the radii depend on T).
  lo.monitor.constants = QuickConstants(scenarios::LoadScenario(kExperiment, {"duration_s=1"}));
  try {
    rig.Loop(ctl.get());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("constants.sample_time_s"), std::string::npos) << e.what();
  }
  lo.monitor.constants = QuickConstants(s);
  lo.monitor.Q = 2.0 * s.common.Q;  // not the controller's Q (‖Q‖ checked by the monitor)
  EXPECT_THROW(rig.Loop(ctl.get()), std::invalid_argument);
}

// A run of the experiment's actor-critic with the CLIK fallback against a simulator with a
// fault; the simulator is kept for its script log.
struct FaultRun : LoopRun {
  std::unique_ptr<ur_sim::UrSim> sim;
};

FaultRun RunWithFault(const std::string& fault, double duration_s = 4.0,
                      void (*tune)(LoopOptions*) = nullptr) {
  LoopRig rig = ExperimentRig(125.0, duration_s, fault);
  auto ctl = rig.Controller();
  auto clik = rig.Controller("clik");
  if (tune) tune(&rig.options);
  return FaultRun{rig.RunRealtime(ctl.get(), clik.get()), std::move(rig.sim)};
}

// Faults other than the watchdog's own run with a long watchdog, so that a loaded CI host
// cannot end them early.
void LongWatchdog(LoopOptions* lo) { lo->watchdog_ms = 1000.0; }

TEST(ControlLoopFaults, DroppedConnectionStopsExitsNonZeroAndKeepsTheLog) {
  FaultRun r = RunWithFault("disconnect@1s", 4.0, LongWatchdog);
  EXPECT_EQ(r.sum.end_reason, EndReason::kDisconnected) << r.sum.message;
  EXPECT_NE(ExitStatus(r.sum.end_reason), 0);
  EXPECT_NE(r.sum.message.find("closed by the controller"), std::string::npos) << r.sum.message;
  // About 1 s of cycles were logged before the drop.
  EXPECT_GT(r.steps.size(), 60u);
  EXPECT_EQ(r.steps.size(), r.cycles.size());
  // The stop went out on a fresh script connection and reached the simulator.
  EXPECT_TRUE(r.sum.stop_sent) << r.sum.stop_detail;
  EXPECT_NE(r.sum.stop_detail.find("reconnecting"), std::string::npos) << r.sum.stop_detail;
  EXPECT_TRUE(LastLineIsStop(*r.sim));
}

TEST(ControlLoopFaults, StaleDataTripsTheWatchdogWithinTwoPeriods) {
  // The time-based watchdog is set long here so that only the stale-data count (2 packages,
  // i.e. 2 periods of robot time, the default) can end the run.
  FaultRun r = RunWithFault("stale@1s", 4.0, LongWatchdog);
  EXPECT_EQ(r.sum.end_reason, EndReason::kWatchdog) << r.sum.message;
  // The client trips at the 2nd consecutive stale package: 2 periods after the last fresh one
  // (3 if the 2nd and 3rd arrived together in one read).
  EXPECT_GE(r.sum.stale_packages, 2);
  EXPECT_LE(r.sum.stale_packages, 3);
  EXPECT_NE(r.sum.message.find("stale data"), std::string::npos) << r.sum.message;
  EXPECT_TRUE(r.sum.stop_sent) << r.sum.stop_detail;
  EXPECT_TRUE(LastLineIsStop(*r.sim));
}

TEST(ControlLoopFaults, LostPackagesTripTheWatchdog) {
  // 20 lost packages (160 ms) against a 40 ms watchdog.
  FaultRun r = RunWithFault("lose@1s:20", 4.0, [](LoopOptions* lo) { lo->watchdog_ms = 40.0; });
  EXPECT_EQ(r.sum.end_reason, EndReason::kWatchdog) << r.sum.message;
  EXPECT_NE(r.sum.message.find("no fresh state"), std::string::npos) << r.sum.message;
  // The gap that ended the run is recorded (period_max_ms only counts gaps a cycle ran after):
  // at least the watchdog's 40 ms, after the last step before the loss at 1 s (step 125 at
  // 125 Hz; earlier only if the watchdog tripped on a host stall first).
  EXPECT_GE(r.sum.watchdog_gap_ms, 40.0);
  EXPECT_GT(r.sum.watchdog_gap_ms, r.sum.period_max_ms);
  EXPECT_LE(r.sum.watchdog_gap_after_step, 125);
  EXPECT_GE(r.sum.watchdog_gap_after_step + 1, static_cast<int>(r.steps.size()));  // k: robot time
  EXPECT_DOUBLE_EQ(r.sum.watchdog_gap_after_s, r.sum.watchdog_gap_after_step / 125.0);
  // The message points to the flag and to host load.
  EXPECT_NE(r.sum.message.find("--watchdog-ms"), std::string::npos) << r.sum.message;
  EXPECT_NE(r.sum.message.find("host's load"), std::string::npos) << r.sum.message;
  EXPECT_NE(r.sum.BriefReport().find("watchdog: the gap after step"), std::string::npos);
  EXPECT_TRUE(LastLineIsStop(*r.sim));
}

// Ride-through: 3 lost packages (24 ms of robot time at 125 Hz) are bridged by the previous
// speedj (t = 4 periods), counted, and the run completes. The watchdog is the test rig's long
// one, so that a stall of the loaded host cannot add a trip; what is asserted is the count,
// which is robot time (package timestamps), not wall time.
TEST(ControlLoopFaults, LostPackagesShorterThanTheWatchdogAreBridgedAndCounted) {
  FaultRun r = RunWithFault("lose@1s:3", 2.0, LongWatchdog);
  EXPECT_EQ(r.sum.end_reason, EndReason::kCompleted) << r.sum.message;
  EXPECT_GE(r.sum.bridged_cycles, 1);
  // At least the 3 lost periods; more only if the client also coalesced packages (skipped).
  EXPECT_GE(r.sum.missed_periods, 3);
  EXPECT_LE(r.sum.missed_periods, 3 + r.sum.skipped_packages);
  EXPECT_EQ(r.sim->stats().packages_lost, 3u);
  EXPECT_TRUE(LastLineIsStop(*r.sim));
}

// CLIK at 125 Hz on the simulated clock with a fault at 1 s (125 packages on any host): the
// loop ends at once with `reason`, its message naming `text`, and a stop on the script port.
void ExpectAStopOnTheFaultsPackage(const std::string& fault, EndReason reason,
                                   const std::string& text) {
  LoopRig rig = testing::LockstepRigFor(Experiment(125.0, 3.0), 125.0, fault);
  auto ctl = rig.Controller("clik");
  const LoopRun r = rig.Run(ctl.get());
  EXPECT_EQ(r.sum.end_reason, reason) << r.sum.message;
  EXPECT_NE(ExitStatus(r.sum.end_reason), 0);
  EXPECT_NE(r.sum.message.find(text), std::string::npos) << r.sum.message;
  EXPECT_GE(r.sum.cycles, 124);
  EXPECT_LE(r.sum.cycles, 127);
  EXPECT_TRUE(r.sum.stop_sent) << r.sum.stop_detail;
  EXPECT_TRUE(LastLineIsStop(*rig.sim));
}

// The operator stops the program (pendant or dashboard) mid-run: the next package reports
// runtime_state STOPPED, and the loop stops streaming (a further speedj on the script port would
// start a new program), sends stopj and ends non-zero.
TEST(ControlLoopFaults, AProgramStoppedByTheOperatorEndsTheLoopWithAStop) {
  EXPECT_EQ(ToString(EndReason::kProgramStopped), "program_stopped");
  ExpectAStopOnTheFaultsPackage("program-stop@1s", EndReason::kProgramStopped, "STOPPED");
}

// A safety input puts the arm in reduced mode mid-run (motion goes on, every speed scaled by
// 0.5): on the first package that reports REDUCED the loop sends stopj and ends `safety_stop`,
// naming the mode, and streams nothing under a scaling no controller's model assumed.
TEST(ControlLoopFaults, ReducedModeEndsTheLoopWithAStopOnTheFirstPackage) {
  ExpectAStopOnTheFaultsPackage("reduced@1s", EndReason::kSafetyStop, "safety_mode REDUCED");
}

// The set-up of the verified controller on the wire at 125 Hz: the ideal actuator (URScript's
// decimals, speedj's ramp at the loop's a) and a rate limit the certificate holds for.
scenarios::Scenario CertifiedOnTheWire(double duration_s) {
  return scenarios::LoadScenario(
      kExperiment, {"sample_time_s=0.008", "duration_s=" + std::to_string(duration_s),
                    "controller=ac-certified", "plant.actuator=ideal",
                    "ac_certified.command_accel_rad_s2=2", "ac_certified.ball_radius_m=2e-3"});
}

// The speed slider at 50 % from 0.5 s: the robot executes half of every command, outside the
// filter's proof (speed scaling 1); the monitor hands over to CLIK on that cycle, naming it.
TEST(ControlLoop, TheVerifiedControllerHandsOverWhenTheSpeedSliderMoves) {
  LoopRig rig = testing::LockstepRigFor(CertifiedOnTheWire(2.0), 125.0, "slider@0.5s:0.5");
  auto ctl = rig.Controller();
  auto clik = rig.Controller("clik");
  SetMonitorTrips(DefaultMonitorTrips(*ctl), &rig.options.monitor);
  const LoopRun r = rig.Run(ctl.get(), clik.get());
  EXPECT_EQ(r.sum.end_reason, EndReason::kCompleted) << r.sum.message;
  ASSERT_TRUE(r.sum.fallback_engaged);
  EXPECT_NE(r.sum.fallback_reason.find("scales every speed by 0.5"), std::string::npos)
      << r.sum.fallback_reason;
  EXPECT_GE(r.sum.fallback_step, 62);
  EXPECT_LE(r.sum.fallback_step, 64);
  const RuntimeMonitor::FilterCounts& n = r.sum.filter_counts;
  EXPECT_EQ(n.speed_scaled, 1);
  // Before the slider every step was within W; the step the slider halved is outside too.
  EXPECT_EQ(n.first_actuator_step, r.sum.fallback_step);
  EXPECT_LE(n.residual_outside, 1);
  EXPECT_GT(n.residual_checked, 55);
  // The ideal actuator's ramp is modelled by the filter: nothing is left in W.
  EXPECT_EQ(r.sum.residual_bound_rad, 0.0);
}

// ur-sim applies the actuator model it is given as ur::ActuatorSim does (one model for the
// simulator, offline runs and the filter): CLIK's commands as the wire carries them (6 decimals,
// toward zero) through an ActuatorSim of the same model give the joint positions ur-sim reported,
// step for step. Latency 1 without a time constant compares ur-sim's own ramp with
// IntegrateActuatorPeriod; τ = 20 ms checks the tracking and the latency queue together. The
// tolerance: the decimal parse against trunc(u·10⁶)/10⁶ differs by an ulp of the speed, T·ulp
// per step, ~10⁻¹⁶ rad over the run; 1e-11 rad leaves room for the summation order.
TEST(ControlLoop, UrSimFollowsTheActuatorModelItIsGiven) {
  for (const double tau : {0.0, 0.02}) {
    ur::ActuatorModel m = ur::ActuatorPreset("ideal");
    m.name = "test";
    m.latency_periods = 1;
    m.time_constant_s = tau;
    const scenarios::Scenario s = Experiment(125.0, 2.0);
    ur_sim::UrSim::Options so = testing::SimOptionsFor(s, 125.0);
    so.lockstep = true;
    so.actuator = m;
    LoopRig rig = testing::RigFor(s, so);
    auto ctl = rig.Controller("clik");
    const LoopRun r = rig.Run(ctl.get());
    ASSERT_EQ(r.sum.end_reason, EndReason::kCompleted) << r.sum.message;
    ASSERT_GT(r.steps.size(), 240u);
    ur::ActuatorSim sim(m, 1.0 / 125.0, r.steps[0].q, 1);
    double worst = 0.0;
    for (std::size_t k = 0; k + 1 < r.steps.size(); ++k) {
      // Consecutive robot steps only (lockstep: every package answered).
      ASSERT_NEAR(r.steps[k + 1].t - r.steps[k].t, 1.0 / 125.0, 1e-9) << k;
      Vector6d sent;
      for (int i = 0; i < 6; ++i) sent[i] = std::trunc(r.steps[k].u[i] * 1e6) / 1e6;
      sim.Step(sent);
      worst = std::max(worst, (sim.q() - r.steps[k + 1].q).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-11) << "tau " << tau;
    // The latency is visible: the first command moves nothing in its own period.
    EXPECT_EQ((r.steps[1].q - r.steps[0].q).cwiseAbs().maxCoeff(), 0.0) << "tau " << tau;
  }
}

// An arm worse than the filter assumes: ur-sim with a period of latency (ur-cb3) behind a filter
// made for the ideal actuator (its ramp modelled, W = 0). The first measured step after a change
// of command is off T u_plant by about T·a_c T = 1.3e-4 rad; the monitor hands over to CLIK
// there, naming the joint and W, and the run completes under CLIK.
TEST(ControlLoop, AnArmWorseThanTheCertificateAssumesTripsTheActuatorCheck) {
  const scenarios::Scenario s = CertifiedOnTheWire(2.0);
  ur_sim::UrSim::Options so = testing::SimOptionsFor(s, 125.0);
  so.lockstep = true;
  so.actuator = ur::ActuatorPreset("ur-cb3");
  LoopRig rig = testing::RigFor(s, so);
  auto ctl = rig.Controller();
  auto clik = rig.Controller("clik");
  SetMonitorTrips(DefaultMonitorTrips(*ctl), &rig.options.monitor);
  const LoopRun r = rig.Run(ctl.get(), clik.get());
  EXPECT_EQ(r.sum.end_reason, EndReason::kCompleted) << r.sum.message;
  ASSERT_TRUE(r.sum.fallback_engaged);
  EXPECT_LE(r.sum.fallback_step, 3);
  EXPECT_NE(r.sum.fallback_reason.find("actuator: joint"), std::string::npos)
      << r.sum.fallback_reason;
  EXPECT_NE(r.sum.fallback_reason.find("W = 0 rad"), std::string::npos) << r.sum.fallback_reason;
  EXPECT_EQ(r.sum.filter_counts.residual_outside, 1);
  EXPECT_EQ(r.sum.active_controller, "clik");
}

// A filtered controller whose actuator the loop cannot honour is refused before anything
// connects: the exact plant (no ramp) on speedj, a ramp faster than the loop's, a command grid
// the URScript line cannot write.
TEST(ControlLoop, RefusesAnActuatorTheLoopCannotHonour) {
  {
    LoopRig rig = RigWithoutSim(scenarios::LoadScenario(
        kExperiment,
        {"sample_time_s=0.008", "controller=ac-certified", "ac_certified.ball_radius_m=2e-3"}));
    rig.options.rate_hz = 125.0;
    auto ctl = rig.Controller();
    try {
      rig.Loop(ctl.get());
      FAIL();
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("plant.actuator"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("'exact'"), std::string::npos) << e.what();
    }
  }
  {
    LoopRig rig = RigWithoutSim(CertifiedOnTheWire(1.0));
    rig.options.rate_hz = 125.0;
    auto ctl = rig.Controller();
    EXPECT_NO_THROW(rig.Loop(ctl.get()));
    rig.options.speedj_accel_rad_s2 = 20.0;  // below the model's 40 rad/s²
    EXPECT_THROW(rig.Loop(ctl.get()), std::invalid_argument);
  }
  LoopOptions lo;
  ur::ActuatorModel m = ur::ActuatorPreset("ideal");
  std::string why;
  EXPECT_TRUE(ActuatorFitsTheLoop(m, lo, &why)) << why;
  m.command_quantum_rad_s = 1e-5;  // a coarser grid the line writes exactly
  EXPECT_TRUE(ActuatorFitsTheLoop(m, lo, &why)) << why;
  m.command_quantum_rad_s = 1.5e-6;
  EXPECT_FALSE(ActuatorFitsTheLoop(m, lo, &why));
  EXPECT_NE(why.find("plant.actuator.command_quantum_rad_s"), std::string::npos) << why;
  m.command_quantum_rad_s = 0.0;
  EXPECT_FALSE(ActuatorFitsTheLoop(m, lo, &why));
}

TEST(ControlLoop, TheDefaultWatchdogIsASustainedLossNotAHiccup) {
  const LoopOptions lo;
  // 50 ms: 25 periods at 500 Hz, 6.25 at 125 Hz, longer than speedj's t at both rates.
  EXPECT_EQ(lo.watchdog_ms, 50.0);
  EXPECT_GT(lo.watchdog_ms * 1e-3, lo.speedj_time_periods / 125.0);
  LoopOptions bad;
  bad.watchdog_ms = 0.0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("watchdog_ms"), std::string::npos) << why;
}

TEST(ControlLoopFaults, ProtectiveStopEndsStreamingAndIsReported) {
  FaultRun r = RunWithFault("protective-stop@1s", 4.0, LongWatchdog);
  EXPECT_EQ(r.sum.end_reason, EndReason::kProtectiveStop) << r.sum.message;
  EXPECT_NE(ExitStatus(r.sum.end_reason), 0);
  bool told = false;
  for (const auto& m : r.sum.robot_messages) told |= m.find("Protective stop") != std::string::npos;
  EXPECT_TRUE(told);
  // After the stop the simulator rejects motion: at most the commands already in flight
  // (one per package received before the client saw safety_mode) were refused, then stopj.
  auto log = r.sim->script_log();
  int rejected_speedj = 0;
  for (const auto& e : log) rejected_speedj += !e.accepted && e.line.rfind("speedj", 0) == 0;
  EXPECT_LE(rejected_speedj, 2);
  EXPECT_TRUE(LastLineIsStop(*r.sim));
}

TEST(ControlLoopFaults, ADelayedStreamIsFlaggedAndLongDelaysTripTheWatchdog) {
  // A 30 ms hold under a long watchdog: the run completes and the gap is on record.
  FaultRun shortd = RunWithFault("delay@1s:30ms", 2.0, LongWatchdog);
  EXPECT_EQ(shortd.sum.end_reason, EndReason::kCompleted) << shortd.sum.message;
  EXPECT_GT(shortd.sum.period_max_ms, 25.0);
  // A 100 ms hold against a 32 ms watchdog: the arm is stopped.
  FaultRun longd =
      RunWithFault("delay@1s:100ms", 3.0, [](LoopOptions* lo) { lo->watchdog_ms = 32.0; });
  EXPECT_EQ(longd.sum.end_reason, EndReason::kWatchdog) << longd.sum.message;
  EXPECT_TRUE(LastLineIsStop(*longd.sim));
}

// A stall longer than speedj's t (4 periods = 32 ms; the stream held 80 ms): the last speedj
// runs out and the arm stops by itself, so the held packages report runtime_state STOPPED. That
// is not an operator's stop (the loop sent nothing in the gap): the run goes on and completes,
// and the next commands move the arm again.
TEST(ControlLoopFaults, ASpeedjThatRanOutDuringAStallIsNotAProgramStop) {
  FaultRun r = RunWithFault("delay@1s:80ms", 2.0, LongWatchdog);
  EXPECT_EQ(r.sum.end_reason, EndReason::kCompleted) << r.sum.message;
  EXPECT_GT(r.sum.period_max_ms, 60.0);
}

TEST(ControlLoop, InterruptStopsTheArm) {
  LoopRig rig = ExperimentRig(125.0, 30.0);
  auto ctl = rig.Controller();
  std::atomic<bool> interrupt{false};
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    interrupt = true;
  });
  const LoopSummary sum = rig.Run(ctl.get(), nullptr, &interrupt).sum;
  t.join();
  EXPECT_EQ(sum.end_reason, EndReason::kInterrupted);
  EXPECT_EQ(ExitStatus(sum.end_reason), 130);
  EXPECT_TRUE(sum.stop_sent);
  EXPECT_TRUE(LastLineIsStop(*rig.sim));
}

TEST(ControlLoop, DryRunSendsNothing) {
  LoopRig rig = ExperimentRig(125.0, 1.0);
  auto ctl = rig.Controller();
  rig.options.dry_run = true;
  const LoopRun run = rig.Run(ctl.get());
  const LoopSummary& sum = run.sum;
  EXPECT_EQ(sum.end_reason, EndReason::kCompleted) << sum.message;
  // Nothing answers the packages, so this runs on the wall clock: a loaded host coalesces
  // some. Every robot period until the end was acted on or counted as missed.
  EXPECT_GT(run.steps.size(), 10u);
  EXPECT_GE(static_cast<int>(run.steps.size()) + sum.missed_periods, 125);
  EXPECT_EQ(sum.commands_sent, 0);
  EXPECT_FALSE(sum.stop_sent);
  EXPECT_TRUE(rig.sim->script_log().empty());
  // The arm did not move: every logged q equals q0.
  for (const StepRecord& r : run.steps) EXPECT_TRUE(r.q.isApprox(rig.scenario.q0, 0.0));
}

TEST(ControlLoop, ConnectFailureIsReportedAndStillTriesToStop) {
  LoopRig rig = RigWithoutSim(Experiment(125.0, 1.0));
  auto ctl = rig.Controller();
  rig.options.rtde_port = 1;  // nothing listens there
  rig.options.script_port = 1;
  rig.options.connect_timeout_s = 0.5;
  const LoopSummary sum = rig.Run(ctl.get()).sum;
  EXPECT_EQ(sum.end_reason, EndReason::kConnectFailed);
  EXPECT_NE(sum.message.find("connect to 127.0.0.1:1"), std::string::npos) << sum.message;
  EXPECT_FALSE(sum.stop_sent);
  EXPECT_NE(sum.stop_detail.find("could not send stopj"), std::string::npos) << sum.stop_detail;
}

TEST(ControlLoop, RejectsAControllerWhoseSampleTimeIsNotTheRobotPeriod) {
  // T = 2 ms
  LoopRig rig = RigWithoutSim(scenarios::LoadScenario(kExperiment, {"duration_s=1"}));
  auto ctl = rig.Controller();
  rig.options.rate_hz = 125.0;
  try {
    rig.Loop(ctl.get());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample_time_s"), std::string::npos) << e.what();
  }
}

// A controller that asks for random, mostly huge joint speeds (no limiting of its own).
class WildController final : public controller::KinematicController {
 public:
  WildController(const scenarios::Scenario& s, controller::CommonOptions c, bool nan_at_50)
      : KinematicController(s.model, c, MakeFf(s)), nan_at_50_(nan_at_50) {}
  std::string_view name() const override { return "wild"; }

 protected:
  void ComputeCommand(int k, controller::StepOutput* out) override {
    std::normal_distribution<double> n(0.0, 5.0);
    for (int i = 0; i < 6; ++i) out->u_raw[i] = n(rng_);
    if (k % 7 == 0) out->u_raw[k % 6] = (k % 2 ? 1 : -1) * 1e9;
    if (nan_at_50_ && k >= 50) out->u_raw[2] = std::nan("");
  }

 private:
  static controller::FeedForward MakeFf(const scenarios::Scenario& s) {
    auto ref = controller::MakeTrajectory(s.reference);
    return controller::FeedForward(controller::FeedForwardRule::kZero, s.model, *ref,
                                   s.common.sample_time_s, 10, s.q0, 1e-12);
  }
  std::mt19937_64 rng_{123};
  bool nan_at_50_;
};

// The experiment for duration_s with a speed-limit mode, a simulator at 125 Hz starting from
// another pose than the scenario's q0, the monitor off and a long watchdog.
LoopRig WildRig(double duration_s, controller::SpeedLimitMode mode) {
  scenarios::Scenario s = Experiment(125.0, duration_s);
  s.common.speed_limit_mode = mode;
  ur_sim::UrSim::Options o;
  o.rate_hz = 125.0;
  o.q0 = {0, -1.57, 0, -1.57, 0, 0};
  o.lockstep = true;  // every package answered: the step of the first NaN is exact
  LoopRig rig = RigFor(std::move(s), o);
  rig.options.monitor.action = MonitorAction::kOff;
  return rig;
}

// The summary's figures keep their units and significant digits (ρ_b = 5e-5 m and W = 1e-6 rad
// printed with 3 decimals read 0.000), and eq. 21's count says whose bound it is.
TEST(LoopSummary, BriefReportPrintsSmallFiguresWithUnitsAndDigits) {
  LoopSummary s;
  s.lyapunov_check = true;
  s.lyapunov_counts.bound21_violated = 7;
  s.filter_check = true;
  s.filter_radius_m = 5e-5;
  s.residual_bound_rad = 1e-6;
  s.filter_counts.max_residual_rad = 3.25e-7;
  const std::string r = s.BriefReport();
  EXPECT_NE(r.find("dV >= 0 outside r = 5e-05 m in"), std::string::npos) << r;
  EXPECT_NE(r.find("residual outside W = 1e-06 rad in"), std::string::npos) << r;
  EXPECT_NE(r.find("(largest 3.25e-07 rad)"), std::string::npos) << r;
  EXPECT_NE(r.find("(21) violated 7"), std::string::npos) << r;
  EXPECT_NE(r.find("the paper's bound for its unfiltered actor-critic, logged for comparison"),
            std::string::npos)
      << r;
  s.filter_check = false;  // the paper's actor-critic itself: no comparison note
  EXPECT_EQ(s.BriefReport().find("logged for comparison"), std::string::npos);
}

// A start away from the scenario's q0 (a second run against the same simulator) is named joint by
// joint, once, before the first command; a start at q0 says nothing.
TEST(ControlLoop, AStartAwayFromQ0IsNamedBeforeTheFirstCommand) {
  scenarios::Scenario s = Experiment(125.0, 0.2);
  ur_sim::UrSim::Options o = testing::SimOptionsFor(s, 125.0);
  o.q0[0] += 0.5;
  o.q0[3] -= 0.25;
  o.lockstep = true;
  LoopRig rig = RigFor(s, o);
  rig.options.expected_start_q_rad = rig.scenario.q0;
  std::vector<std::string> said;
  rig.options.on_start_offset = [&said](const std::string& m) { said.push_back(m); };
  auto clik = rig.Controller("clik");
  const LoopRun run = rig.Run(clik.get());
  EXPECT_EQ(run.sum.end_reason, EndReason::kCompleted) << run.sum.message;
  ASSERT_EQ(said.size(), 1u);
  EXPECT_EQ(said[0], run.sum.start_offset);
  EXPECT_NE(said[0].find("q1 (shoulder) = "), std::string::npos) << said[0];
  EXPECT_NE(said[0].find(": 0.5 rad"), std::string::npos) << said[0];
  EXPECT_NE(said[0].find("q4 (wrist_1) = "), std::string::npos) << said[0];
  EXPECT_NE(said[0].find(": -0.25 rad"), std::string::npos) << said[0];
  EXPECT_EQ(said[0].find("q2"), std::string::npos) << said[0];
  EXPECT_NEAR(run.sum.start_max_offset_rad, 0.5, 1e-9);

  LoopRig at_q0 = testing::LockstepRigFor(Experiment(125.0, 0.2), 125.0);
  at_q0.options.expected_start_q_rad = at_q0.scenario.q0;
  bool called = false;
  at_q0.options.on_start_offset = [&called](const std::string&) { called = true; };
  auto clik0 = at_q0.Controller("clik");
  const LoopRun run0 = at_q0.Run(clik0.get());
  EXPECT_FALSE(called);
  EXPECT_EQ(run0.sum.start_offset, "");
}

// Property: whatever the controller asks for, no speedj beyond the joint speed limits
// reaches the wire (checked on the simulator's received lines, parsed independently).
TEST(ControlLoop, CommandsBeyondTheSpeedLimitsNeverReachTheWire) {
  LoopRig rig = WildRig(1.5, controller::SpeedLimitMode::kNone);
  const scenarios::Scenario& s = rig.scenario;
  const ur_sim::UrSim& sim = *rig.sim;
  controller::CommonOptions c = s.common;
  WildController wild(s, c, false);
  rig.options.duration_s = 0.8;  // the random walk must stay inside the ±2π joint range
  const LoopSummary sum = rig.Run(&wild).sum;
  EXPECT_EQ(sum.end_reason, EndReason::kCompleted) << sum.message;
  EXPECT_GT(sum.guard_clamps, 10);
  int speedj = 0;
  for (const auto& e : sim.script_log()) {
    ur_io::script::Command cmd;
    std::string why;
    ASSERT_TRUE(ur_io::script::ParseLine(e.line, &cmd, &why)) << e.line << ": " << why;
    if (cmd.kind != ur_io::script::CommandKind::kSpeedj) continue;
    ++speedj;
    for (int i = 0; i < 6; ++i) {
      ASSERT_LE(std::abs(cmd.vec[i]), s.model.qd_max_rad_s[i]) << e.line;
    }
  }
  EXPECT_EQ(speedj, sum.commands_sent);
  EXPECT_EQ(sim.stats().protective_stops, 0);
}

TEST(ControlLoop, NonFiniteControllerOutputStopsTheArm) {
  LoopRig rig = WildRig(2.0, controller::SpeedLimitMode::kClamp);
  WildController wild(rig.scenario, rig.scenario.common, true);
  const LoopSummary sum = rig.Run(&wild).sum;
  EXPECT_EQ(sum.end_reason, EndReason::kNonFiniteCommand) << sum.message;
  EXPECT_NE(sum.message.find("non_finite_output"), std::string::npos) << sum.message;
  EXPECT_TRUE(LastLineIsStop(*rig.sim));
  // Every step before the first non-finite output was sent, nothing after it.
  EXPECT_GE(sum.commands_sent, 40);
  EXPECT_LE(sum.commands_sent, 50);
  EXPECT_EQ(CountLines(*rig.sim, "speedj"), sum.commands_sent);
}

// Drives the error away from zero along the task-space error direction: u = -k J^T e.
class Diverging final : public controller::KinematicController {
 public:
  Diverging(const scenarios::Scenario& s) : KinematicController(s.model, s.common, MakeFf(s)) {}
  std::string_view name() const override { return "diverging"; }

 protected:
  void ComputeCommand(int, controller::StepOutput* out) override {
    out->u_raw = -2.0 * out->J.transpose() * out->e;
  }

 private:
  static controller::FeedForward MakeFf(const scenarios::Scenario& s) {
    auto ref = controller::MakeTrajectory(s.reference);
    return controller::FeedForward(controller::FeedForwardRule::kZero, s.model, *ref,
                                   s.common.sample_time_s, 10, s.q0, 1e-12);
  }
};

TEST(ControlLoop, MonitorTripSwitchesToTheClikFallbackAndLogsIt) {
  LoopRig rig = testing::LockstepExperimentRig(125.0, 8.0);
  Diverging bad(rig.scenario);
  auto clik = rig.Controller("clik");
  const LoopRun run = rig.Run(&bad, clik.get());
  const LoopSummary& sum = run.sum;
  EXPECT_EQ(sum.end_reason, EndReason::kCompleted) << sum.message;
  ASSERT_TRUE(sum.fallback_engaged);
  EXPECT_EQ(sum.active_controller, "clik");
  EXPECT_LE(sum.fallback_step, 10);  // 5 increasing steps, plus start-up
  ASSERT_FALSE(sum.faults.empty());
  EXPECT_NE(sum.faults[0].find("switched from diverging to clik"), std::string::npos)
      << sum.faults[0];
  EXPECT_TRUE(run.cycles.back().fallback_active);
  EXPECT_LT(run.steps.back().e_norm, 0.01);  // CLIK converged
}

TEST(ControlLoop, MonitorTripWithoutFallbackStops) {
  LoopRig rig = testing::LockstepExperimentRig(125.0, 4.0);
  Diverging bad(rig.scenario);
  rig.options.monitor.action = MonitorAction::kStop;
  const LoopSummary sum = rig.Run(&bad).sum;
  EXPECT_EQ(sum.end_reason, EndReason::kMonitorStop) << sum.message;
  EXPECT_TRUE(LastLineIsStop(*rig.sim));
}

TEST(ControlLoop, RefusesFiveHundredHertzOnACb3Controller) {
  LoopRig rig = RigFor(Experiment(500.0, 1.0), 125.0);  // reports a 3.x controller
  auto ctl = rig.Controller();
  rig.options.rate_hz = 500.0;
  const LoopSummary sum = rig.Run(ctl.get()).sum;
  EXPECT_EQ(sum.end_reason, EndReason::kConnectFailed);
  EXPECT_NE(sum.message.find("at most 125 Hz"), std::string::npos) << sum.message;
}

TEST(ControlLoop, NamesAndPercentiles) {
  for (int i = 0; i <= static_cast<int>(EndReason::kSendFailed); ++i) {
    EXPECT_EQ(EndReasonFromString(ToString(static_cast<EndReason>(i))), static_cast<EndReason>(i));
  }
  EXPECT_DOUBLE_EQ(Percentile({3, 1, 2, 4}, 50), 2);
  EXPECT_DOUBLE_EQ(Percentile({3, 1, 2, 4}, 99), 4);
  EXPECT_DOUBLE_EQ(Percentile({}, 50), 0);
}

}  // namespace
}  // namespace lyapac::robot
