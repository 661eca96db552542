#include "solvers/ground_truth.h"

#include <stdexcept>
#include <string>

#include "ur/kinematics.h"

namespace lyapac::solvers {

GroundTruthSetup MakeGroundTruthSetup(const controller::RunSpec& run, int horizon_steps) {
  GroundTruthSetup setup;
  setup.model = run.model;
  setup.common = run.common;
  setup.feedforward = run.feedforward;
  setup.q0 = run.q0;
  setup.horizon_steps = horizon_steps;
  setup.enforce_speed_limits = run.common.speed_limit_mode != controller::SpeedLimitMode::kNone;
  setup.enforce_position_limits = true;
  return setup;
}

TrackingProblemSpec MakeGroundTruthSpec(const GroundTruthSetup& setup,
                                        const controller::Trajectory& reference,
                                        std::vector<Vector6d>* reference_path) {
  const int N = setup.horizon_steps;
  if (N < 1) {
    throw std::invalid_argument("horizon: expected at least one step, got " + std::to_string(N));
  }
  std::string why;
  if (!setup.common.IsValid(&why)) throw std::invalid_argument(why);
  const double T = setup.common.sample_time_s;
  TrackingProblemSpec s;
  s.sample_time_s = T;
  s.Q = setup.common.Q;
  s.R = setup.common.R;
  s.Q_terminal = setup.Q_terminal;
  s.q0 = setup.q0;
  s.x_d.resize(N + 1);
  for (int k = 0; k <= N; ++k) s.x_d[k] = reference.Position(k * T);

  // IK reference joint path q_r(0..N) (throws when the reference is unreachable).
  const controller::FeedForward path(controller::FeedForwardRule::kReferenceJoint, setup.model,
                                     reference, T, N, setup.q0, setup.common.pinv_rel_tol);
  const std::vector<Vector6d>& q_r = path.reference_joint_path();
  controller::FeedForward ff(setup.feedforward, setup.model, reference, T, N, setup.q0,
                             setup.common.pinv_rel_tol);
  ur::Ur10Data data(setup.model);
  s.u_d.resize(N);
  for (int k = 0; k < N; ++k) {
    ur::ComputeKinematics(setup.model, q_r[k], &data);
    const Vector3d G = s.x_d[k + 1] - s.x_d[k];
    ff.Compute(k, data.J_position, G, &s.u_d[k]);
  }
  if (reference_path) *reference_path = q_r;

  s.enforce_speed_limits = setup.enforce_speed_limits;
  s.qd_max_rad_s = setup.model.qd_max_rad_s;
  s.enforce_position_limits = setup.enforce_position_limits;
  s.q_min_rad = setup.model.q_min_rad;
  s.q_max_rad = setup.model.q_max_rad;
  s.deadline_step = setup.deadline_step;
  s.deadline_radius_m = setup.deadline_radius_m;
  return s;
}

Trajectory TrajectoryFromRun(const std::vector<controller::StepRecord>& steps, int N,
                             double sample_time_s) {
  if (N < 1 || static_cast<int>(steps.size()) < N) {
    throw std::invalid_argument("run: expected at least " + std::to_string(N) +
                                " logged steps, got " + std::to_string(steps.size()));
  }
  Trajectory t;
  t.q.resize(N + 1);
  t.u.resize(N);
  for (int k = 0; k < N; ++k) {
    t.q[k] = steps[k].q;
    t.u[k] = steps[k].u;
  }
  t.q[N] = t.q[N - 1] + sample_time_s * t.u[N - 1];
  return t;
}

}  // namespace lyapac::solvers
