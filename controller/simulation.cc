#include "controller/simulation.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "controller/lyapunov_filter.h"

namespace lyapac::controller {

int NumSteps(double duration_s, double sample_time_s) {
  return static_cast<int>(std::llround(duration_s / sample_time_s));
}

StepRecord MakeStepRecord(double t, const Vector6d& q, const Vector6d& u, bool clamped,
                          const Vector3d& x_d, const StepOutput& out, double sample_time_s,
                          double* sum_sq, std::size_t count) {
  const double T = sample_time_s;
  StepRecord r;
  r.t = t;
  r.q = q;
  r.u = u;
  r.u_d = out.u_d;
  r.x = out.x;
  r.x_d = x_d;
  r.e = out.e;
  r.e_norm = out.e.norm();
  *sum_sq += r.e_norm * r.e_norm;
  r.running_rms = std::sqrt(*sum_sq / static_cast<double>(count));
  r.actor_norm = out.actor_norm;
  r.critic_norm = out.critic_norm;
  r.psi = out.psi;
  r.clamped = clamped;
  r.limited_joints = out.limited_joints;
  r.critic_flags = out.critic_flags;
  r.filter_flags = out.filter_flags;
  r.status = out.status;
  r.G_minus_Gd_norm = (out.G - T * out.J * out.u_d).norm();
  r.delta_ec_norm = out.delta_ec.norm();
  r.q_pred = out.q_pred;
  r.e_pred_norm = out.e_pred.norm();
  return r;
}

SimulationResult Simulate(const Trajectory& reference, KinematicController* controller,
                          const SimulationOptions& options) {
  if (!(options.duration_s > 0.0) || !std::isfinite(options.duration_s)) {
    throw std::invalid_argument("duration_s: expected a finite value > 0, got " +
                                std::to_string(options.duration_s));
  }
  if (!options.q0.allFinite()) {
    throw std::invalid_argument("initial_joint_positions_rad: expected finite values");
  }
  const double T = controller->common().sample_time_s;
  const int n = NumSteps(options.duration_s, T);
  if (n < 1) throw std::invalid_argument("duration_s: shorter than one sample time");
  SimulationResult result;
  result.steps.resize(static_cast<size_t>(n));
  Vector6d q = options.q0;
  StepOutput out;
  double sum_sq = 0.0;
  const bool exact = options.actuator.name == "exact";
  ur::ActuatorSim arm(options.actuator, T, options.q0, options.actuator_seed);
  const Vector6d& limits = controller->model().qd_max_rad_s;
  // A controller that predicts across its actuator's latency gets the reference d periods ahead.
  const int d = controller->lookahead_periods();
  controller::ReferenceAhead ahead;
  for (int k = 0; k < n; ++k) {
    const double t = k * T;
    const Vector3d x_d = reference.Position(t);
    const Vector3d x_d_next = reference.Position(t + T);
    if (d > 0) ahead = ReferenceAheadOf(reference, k, d, T);
    controller->Step(k, q, x_d, x_d_next, &out, d > 0 ? &ahead : nullptr);
    if (!exact) {
      // The command as sent (the URScript line's grid, within the limits).
      for (int j = 0; j < kNumJoints; ++j)
        out.u[j] = ur::QuantizeSpeed(out.u[j], options.actuator.command_quantum_rad_s, limits[j]);
    }
    result.steps[static_cast<size_t>(k)] =
        MakeStepRecord(t, q, out.u, out.clamped, x_d, out, T, &sum_sq, static_cast<size_t>(k + 1));
    if (exact) {
      q += T * out.u;  // (eq. 1)
    } else {
      q = arm.Step(out.u);
    }
    if (options.observer) options.observer(k, *controller);
  }
  result.summary = Summarize(result.steps, controller->model(), T);
  return result;
}

SimulationSummary Summarize(const std::vector<StepRecord>& steps, const ur::UrModel& model,
                            double sample_time_s) {
  SimulationSummary s;
  s.steps = static_cast<int>(steps.size());
  s.duration_s = s.steps * sample_time_s;
  if (steps.empty()) return s;
  const size_t n = steps.size();
  const size_t tail_start = n - std::max<size_t>(1, n / 5);
  double tail_sq = 0.0;
  for (size_t k = tail_start; k < n; ++k) tail_sq += steps[k].e_norm * steps[k].e_norm;
  s.rms_error_m = std::sqrt(tail_sq / static_cast<double>(n - tail_start));
  s.final_error_m = steps.back().e_norm;
  // Settling: last index at or above 1 cm.
  std::optional<size_t> last_above;
  for (size_t k = 0; k < n; ++k) {
    const StepRecord& r = steps[k];
    if (!(r.e_norm < 0.01)) last_above = k;
    if (!s.first_below_1cm_s && r.e_norm < 0.01) s.first_below_1cm_s = r.t;
    for (int j = 0; j < kNumJoints; ++j) {
      s.max_abs_joint_speed_rad_s[j] = std::max(s.max_abs_joint_speed_rad_s[j], std::abs(r.u[j]));
      if (std::abs(r.u[j]) > model.qd_max_rad_s[j] * (1.0 + 1e-12)) ++s.speed_limit_violations;
    }
    if (r.clamped) ++s.clamped_steps;
    if (r.limited_joints > 0) ++s.raw_limit_exceedances;
    s.accumulated_cost += r.psi;
    if (r.status != StepStatus::kOk) ++s.error_steps;
    if (((r.q - model.q_min_rad).array() < 0.0).any() ||
        ((model.q_max_rad - r.q).array() < 0.0).any()) {
      ++s.joint_limit_violations;
    }
    if (r.critic_flags != 0) ++s.critic_degenerate_steps;
    if (r.filter_flags & kFilterActive) ++s.filter_active_steps;
    if (r.filter_flags & kFilterConstraint) ++s.filter_constraint_steps;
    if (r.filter_flags & kFilterInfeasible) ++s.filter_infeasible_steps;
    s.max_G_minus_Gd_norm = std::max(s.max_G_minus_Gd_norm, r.G_minus_Gd_norm);
  }
  if (!last_above) {
    s.time_to_1cm_s = 0.0;
  } else if (*last_above + 1 < n) {
    s.time_to_1cm_s = steps[*last_above + 1].t;
  }
  return s;
}

}  // namespace lyapac::controller
