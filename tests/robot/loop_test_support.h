#pragma once
/// Set-ups of the robot-loop tests: a scenario (the paper's experiment at a robot rate), its
/// reference, a loopback simulator at its model and q0 (tests/ur_sim/test_support.h's StartSim),
/// and the loop's options pointing at that simulator; one call runs a ControlLoop on them.

#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "controller/registry.h"
#include "controller/simulation.h"
#include "controller/trajectory.h"
#include "robot/control_loop.h"
#include "robot/realtime.h"
#include "scenarios/scenario.h"
#include "tests/ur_sim/test_support.h"
#include "ur_sim/fault.h"
#include "ur_sim/ur_sim.h"

namespace lyapac::robot::testing {

inline const char* kExperiment = LYAPAC_SOURCE_DIR "/scenarios/paper-experiment.yaml";

/// The paper's experiment scenario at T = 1/rate_hz for duration_s.
inline scenarios::Scenario Experiment(double rate_hz, double duration_s) {
  return scenarios::LoadScenario(kExperiment, {"sample_time_s=" + std::to_string(1.0 / rate_hz),
                                               "duration_s=" + std::to_string(duration_s)});
}

/// Simulator options for a scenario: its model at rate_hz, starting at its q0, with `faults`.
inline ur_sim::UrSim::Options SimOptionsFor(const scenarios::Scenario& s, double rate_hz,
                                            const std::string& faults = "") {
  ur_sim::UrSim::Options o;
  o.rate_hz = rate_hz;
  o.model = s.model.type;
  for (int i = 0; i < 6; ++i) o.q0[i] = s.q0[i];
  o.faults = ur_sim::ParseFaults(faults);
  return o;
}

/// The loop's options for a simulator: its ports, the rate, the scenario's duration and Q.
inline LoopOptions OptionsFor(const ur_sim::UrSim& sim, const scenarios::Scenario& s,
                              double rate_hz) {
  LoopOptions lo;
  lo.rtde_port = sim.rtde_port();
  lo.script_port = sim.script_port();
  lo.rate_hz = rate_hz;
  lo.duration_s = s.duration_s;
  lo.monitor.Q = s.common.Q;
  // Scheduler-proof: a loaded 2-core CI host stalls a test process for tens of ms (one such
  // stall ended a run at the default 50 ms once), and what these tests check is not the
  // watchdog. 1 s rides through any stall seen and still ends a run whose simulator died;
  // the tests of the watchdog itself set it (ControlLoopFaults.*, with injected faults).
  lo.watchdog_ms = 1000.0;
  return lo;
}

/// What a run of the loop returned and logged.
struct LoopRun {
  LoopSummary sum;
  std::vector<controller::StepRecord> steps;
  std::vector<CycleRecord> cycles;
};

/// A scenario, its reference, a simulator (may be null: nothing listens) and the loop's options;
/// the options may be changed before a run.
struct LoopRig {
  scenarios::Scenario scenario;
  std::unique_ptr<controller::Trajectory> reference;
  std::unique_ptr<ur_sim::UrSim> sim;
  LoopOptions options;

  /// One of the scenario's controllers by name (default: the scenario's own).
  std::unique_ptr<controller::KinematicController> Controller(const std::string& name = "") const {
    return controller::MakeController(scenario, name.empty() ? scenario.controller : name);
  }
  /// A loop on the rig with these controllers and the current options.
  ControlLoop Loop(controller::KinematicController* primary,
                   controller::KinematicController* fallback = nullptr) const {
    return ControlLoop(scenario.model, *reference, primary, fallback, options);
  }
  /// Runs a loop on the calling thread.
  LoopRun Run(controller::KinematicController* primary,
              controller::KinematicController* fallback = nullptr,
              const std::atomic<bool>* interrupt = nullptr) const {
    ControlLoop loop = Loop(primary, fallback);
    LoopRun r;
    r.sum = loop.Run(interrupt, &r.steps, &r.cycles);
    return r;
  }
  /// Runs a loop on a thread with SCHED_FIFO when the process may (as run-ur does), so that a
  /// loaded CI host does not starve it; unprivileged, it runs on the default scheduler.
  LoopRun RunRealtime(controller::KinematicController* primary,
                      controller::KinematicController* fallback = nullptr) const {
    ControlLoop loop = Loop(primary, fallback);
    LoopRun r;
    std::thread t([&] {
      ConfigureRealtime(/*lock_memory=*/false, /*priority=*/60);
      r.sum = loop.Run(nullptr, &r.steps, &r.cycles);
    });
    t.join();
    return r;
  }
};

/// A rig for a scenario without a simulator: the loop's default options with the scenario's Q.
inline LoopRig RigWithoutSim(scenarios::Scenario s) {
  LoopRig rig;
  rig.scenario = std::move(s);
  rig.reference = controller::MakeTrajectory(rig.scenario.reference);
  rig.options.monitor.Q = rig.scenario.common.Q;
  return rig;
}

/// A rig for a scenario: a simulator started with sim_options (on free ports) and the loop's
/// options pointing at it, at the simulator's rate.
inline LoopRig RigFor(scenarios::Scenario s, const ur_sim::UrSim::Options& sim_options) {
  LoopRig rig;
  rig.scenario = std::move(s);
  rig.reference = controller::MakeTrajectory(rig.scenario.reference);
  rig.sim = ur_sim::testing::StartSim(sim_options);
  rig.options = OptionsFor(*rig.sim, rig.scenario, sim_options.rate_hz);
  // On the simulated clock no command is late and the host's clock says nothing about one.
  rig.options.timing_check = !sim_options.lockstep;
  return rig;
}

/// A rig for a scenario: a simulator of its model and q0 at rate_hz with `faults`.
inline LoopRig RigFor(scenarios::Scenario s, double rate_hz, const std::string& faults = "") {
  const ur_sim::UrSim::Options o = SimOptionsFor(s, rate_hz, faults);
  return RigFor(std::move(s), o);
}

/// A rig whose simulator runs on its simulated clock (UrSim::Options::lockstep): a tick per
/// answered package, so the loop acts on every package however loaded the host is. For tests
/// whose subject is not timing. Faults there are in robot time and only those about the robot
/// (protective-stop, program-stop, slider); the others need the wall clock (RigFor).
inline LoopRig LockstepRigFor(scenarios::Scenario s, double rate_hz,
                              const std::string& faults = "") {
  ur_sim::UrSim::Options o = SimOptionsFor(s, rate_hz, faults);
  o.lockstep = true;
  return RigFor(std::move(s), o);
}

/// The paper's experiment at rate_hz for duration_s on a lockstep simulator.
inline LoopRig LockstepExperimentRig(double rate_hz, double duration_s) {
  return LockstepRigFor(Experiment(rate_hz, duration_s), rate_hz);
}

/// A rig for the paper's experiment at rate_hz for duration_s.
inline LoopRig ExperimentRig(double rate_hz, double duration_s, const std::string& faults = "") {
  return RigFor(Experiment(rate_hz, duration_s), rate_hz, faults);
}

}  // namespace lyapac::robot::testing
