#pragma once
/// The run directory of `lyapac run-ur`: scenario.yaml, steps.csv (simulate's columns, then the
/// robot loop's per-cycle columns) and summary.json (simulate's summary of the logged steps,
/// then how the loop ended, its timing, the stop, the runtime monitor with the exact Lyapunov
/// check, and the real-time set-up).

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "controller/simulation.h"
#include "lyapunov/certificate.h"
#include "reports/run_directory.h"
#include "robot/control_loop.h"
#include "robot/preflight.h"
#include "robot/realtime.h"
#include "scenarios/scenario.h"

namespace lyapac::reports {

/// How run-ur was set up beyond the loop's options, as summary.json records it.
struct RunUrSetup {
  double scenario_sample_time_s = 0.0;       ///< the scenario file's T [s] (run-ur uses 1/rate)
  std::string uub_radius_source;             ///< where the monitor's UUB radius came from
  std::string constants_source = "none";     ///< where the design constants came from
  double constants_compute_s = 0.0;          ///< time to compute them at start-up [s]
  std::string fallback_controller = "none";  ///< the fallback's name, or "none"
  robot::RealtimeStatus realtime;            ///< memory locking and scheduling of the run
  /// The certificate given with --certificate (checked compatible), or null.
  std::shared_ptr<const lyapunov::Certificate> certificate;
  std::string certificate_path;
  /// The pre-flight checks (robot::Preflight::Summary as JSON), or null when skipped.
  nlohmann::json preflight;
  /// The arm's model and calibration (KinematicsJson / RobotKinematicsJson); null: the
  /// scenario's model as KinematicsJson gives it.
  nlohmann::json kinematics;
};

/// FNV-1a (64 bit) of the doubles' IEEE-754 bit patterns in the given order, as 16 hex digits:
/// a hash of a calibration's values (lyapac's own; equal values give equal hashes).
std::string ValuesHash(const std::vector<double>& values);

/// summary.json "kinematics" of a model from the scenario: {"model", "frame", "calibration":
/// {"source": "none"} or {"source": "file", "path", "hash" (the file's), "values_hash" (of x,
/// y, z, roll, pitch, yaw per joint), "tcp_deviation_m" (from the nominal model), "joints"}}.
nlohmann::json KinematicsJson(const ur::UrModel& model);

/// summary.json "kinematics" of a model read from the robot: {"model", "frame", "calibration":
/// {"source": "robot", "nominal" (the robot sent the nominal table), "hash" (URCL style),
/// "values_hash" (of θ, a, d, α per joint), "checksum", "calibration_status",
/// "tcp_deviation_m", "dh" and "dh_deltas" (robot − nominal), "software_version"}}.
nlohmann::json RobotKinematicsJson(const robot::RobotCalibration& c, const ur::UrModel& nominal);

/// steps.csv: StepsCsvHeader()'s columns, then robot_time_s, latency_ms, period_ms, late,
/// skipped_packages, monitor_flags, lyapunov_delta, residual_m, fallback_active, guard_clamped,
/// sent, lc_delta, lc_bound21, lc_flags, command_age_ms, off_schedule, braking; one row per
/// cycle (steps[i] with cycles[i]).
std::string UrStepsCsv(const std::vector<controller::StepRecord>& steps,
                       const std::vector<robot::CycleRecord>& cycles);

/// One line of run-ur's text summary from a "kinematics" block: "  kinematics  ur5e, calibration
/// from <source> ..., TCP within X mm of nominal".
std::string KinematicsLine(const nlohmann::json& kinematics);

/// summary.json content: SummaryJson(scenario, scenario.controller, summary) at the robot period
/// T = 1/options.rate_hz, then the loop's end reason and exit status, cycle counts and latency,
/// the robot and speedj settings, the kinematics (model and calibration), the watchdog, the stop,
/// the monitor block (with its "lyapunov" block: the design constants and the exact check's
/// counters) and the real-time block.
nlohmann::json RunUrSummaryJson(const scenarios::Scenario& scenario,
                                const controller::SimulationSummary& summary,
                                const robot::LoopOptions& options, const RunUrSetup& setup,
                                const robot::LoopSummary& loop);

/// Writes scenario.yaml, steps.csv and summary.json of a run into `dir` and commits it. Returns
/// the summary of the logged steps (controller::Summarize at the robot period). Throws
/// std::runtime_error naming the path when a file cannot be written.
controller::SimulationSummary WriteRunUrDirectory(
    const scenarios::Scenario& scenario, const robot::LoopOptions& options, const RunUrSetup& setup,
    const robot::LoopSummary& loop, const std::vector<controller::StepRecord>& steps,
    const std::vector<robot::CycleRecord>& cycles, RunDirectory* dir);

}  // namespace lyapac::reports
