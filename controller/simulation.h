#pragma once
/// Closed-loop simulation on the true nonlinear plant: q(k+1) = q(k) + T u(k) (eq. 1) and
/// x(k+1) = f(q(k+1)) by forward kinematics (not the Euler output map).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "controller/controller.h"
#include "controller/trajectory.h"
#include "ur/actuator.h"

namespace lyapac::controller {

/// One logged step.
struct StepRecord {
  double t = 0.0;
  Vector6d q = Vector6d::Zero();
  Vector6d u = Vector6d::Zero();
  Vector6d u_d = Vector6d::Zero();
  Vector3d x = Vector3d::Zero();
  Vector3d x_d = Vector3d::Zero();
  Vector3d e = Vector3d::Zero();
  double e_norm = 0.0;
  double running_rms = 0.0;  ///< RMS of ‖e‖ over steps 0..k
  double actor_norm = 0.0;
  double critic_norm = 0.0;
  double psi = 0.0;
  bool clamped = false;
  int limited_joints = 0;
  std::uint32_t critic_flags = 0;
  std::uint32_t filter_flags = 0;  ///< Lyapunov filter bits (ac-certified), 0 otherwise
  StepStatus status = StepStatus::kOk;
  double G_minus_Gd_norm = 0.0;  ///< ‖G − G_d‖: zero means the Lyapunov law cannot act
  double delta_ec_norm = 0.0;
  /// The state the command was computed for (StepOutput::q_pred, ‖e_pred‖): q and ‖e‖ unless
  /// the controller predicts across a latency.
  Vector6d q_pred = Vector6d::Zero();
  double e_pred_norm = 0.0;
};

/// The record of step k = t / T from the controller's output: q the joint state the step saw,
/// u the command applied (out.u in simulation; on the robot the wire-guarded command) and
/// `clamped` whether limiting changed it, x_d the reference x_d(k). Adds ‖e‖² to *sum_sq, the
/// sum over the logged steps, and takes the running RMS over `count` of them (this one
/// included).
StepRecord MakeStepRecord(double t, const Vector6d& q, const Vector6d& u, bool clamped,
                          const Vector3d& x_d, const StepOutput& out, double sample_time_s,
                          double* sum_sq, std::size_t count);

/// Headline numbers of a run.
struct SimulationSummary {
  int steps = 0;
  double duration_s = 0.0;
  double rms_error_m = 0.0;  ///< RMS of ‖e‖ over the last 20 % of the steps
  double final_error_m = 0.0;
  /// First time after which ‖e‖ stays below 1 cm to the end (nullopt if never).
  std::optional<double> time_to_1cm_s;
  /// First time ‖e‖ < 1 cm (nullopt if never).
  std::optional<double> first_below_1cm_s;
  Vector6d max_abs_joint_speed_rad_s = Vector6d::Zero();  ///< of the commands sent
  int speed_limit_violations = 0;   ///< (step, joint) pairs sent beyond the limit
  int clamped_steps = 0;            ///< steps where limiting changed the command
  int raw_limit_exceedances = 0;    ///< steps where the controller asked beyond a limit
  double accumulated_cost = 0.0;    ///< Σ_k ψ(k) (eq. 5, truncated at the horizon)
  int error_steps = 0;              ///< steps with a non-ok status
  int joint_limit_violations = 0;   ///< steps with q outside [q_min, q_max]
  int critic_degenerate_steps = 0;  ///< steps with any critic flag
  double max_G_minus_Gd_norm = 0.0;
  int filter_active_steps = 0;      ///< steps where the Lyapunov filter changed û
  int filter_constraint_steps = 0;  ///< ... where its decrease constraint bound
  int filter_infeasible_steps = 0;  ///< ... where no command within the limits met it
};

struct SimulationOptions {
  double duration_s = 20.0;
  Vector6d q0 = Vector6d::Zero();
  /// What the command goes through (ur/actuator.h): exact integrates q(k+1) = q(k) + T u(k)
  /// (eq. 1); any other model runs ur::ActuatorSim on the command as sent (rounded to the
  /// model's quantum within the speed limits).
  ur::ActuatorModel actuator;
  std::uint64_t actuator_seed = 1;  ///< the actuator's noise and jitter
  /// Called after every step with k and the controller (e.g. to trace weights); may be empty.
  std::function<void(int, const KinematicController&)> observer;
};

struct SimulationResult {
  std::vector<StepRecord> steps;
  SimulationSummary summary;
};

/// Runs the closed loop for round(duration / T) steps. The controller is used as it is (call
/// Reset() first for a fresh run). Throws std::invalid_argument on a non-positive duration.
SimulationResult Simulate(const Trajectory& reference, KinematicController* controller,
                          const SimulationOptions& options);

/// Number of steps the simulation takes for a duration and sample time.
int NumSteps(double duration_s, double sample_time_s);

/// Summary of a logged run (used by Simulate and by the robot loop).
SimulationSummary Summarize(const std::vector<StepRecord>& steps, const ur::UrModel& model,
                            double sample_time_s);

}  // namespace lyapac::controller
