#include "controller/controller.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>

namespace lyapac::controller {

std::string_view ToString(StepStatus v) { return common::NameOf<StepStatus>(kStepStatusNames, v); }

std::string_view ToString(SpeedLimitMode v) {
  return common::NameOf<SpeedLimitMode>(kSpeedLimitModeNames, v);
}

SpeedLimitMode SpeedLimitModeFromString(std::string_view name) {
  return common::ValueOf<SpeedLimitMode>(kSpeedLimitModeNames, name, "robot.speed_limit_mode");
}

namespace {
template <int N>
bool CheckSpd(const Eigen::Matrix<double, N, N>& A, const char* name, std::string* why) {
  auto fail = [&](const std::string& m) {
    if (why) *why = std::string(name) + ": " + m;
    return false;
  };
  if (!A.allFinite()) return fail("expected finite entries");
  const double asym = (A - A.transpose()).cwiseAbs().maxCoeff();
  if (asym > 1e-12 * std::max(1.0, A.cwiseAbs().maxCoeff())) {
    return fail("expected a symmetric matrix, got max |A - Aᵀ| = " + std::to_string(asym));
  }
  Eigen::LLT<Eigen::Matrix<double, N, N>> llt(A);
  if (llt.info() != Eigen::Success) return fail("expected a positive definite matrix");
  return true;
}
}  // namespace

bool CommonOptions::IsValid(std::string* why) const {
  if (!(sample_time_s > 0.0) || !std::isfinite(sample_time_s)) {
    if (why)
      *why = "sample_time_s: expected a finite value > 0, got " + std::to_string(sample_time_s);
    return false;
  }
  if (!CheckSpd<3>(Q, "cost.Q", why)) return false;
  if (!CheckSpd<6>(R, "cost.R", why)) return false;
  if (!(pinv_rel_tol > 0.0 && pinv_rel_tol < 1.0)) {
    if (why) *why = "pinv_rel_tol: expected 0 < value < 1";
    return false;
  }
  return true;
}

int ApplySpeedLimits(SpeedLimitMode mode, const Vector6d& qd_max, Vector6d* u) {
  int over = 0;
  double worst = 1.0;
  for (int i = 0; i < kNumJoints; ++i) {
    const double r = std::abs((*u)[i]) / qd_max[i];
    if (r > 1.0) {
      ++over;
      worst = std::max(worst, r);
    }
  }
  if (over == 0) return 0;
  if (mode == SpeedLimitMode::kClamp) {
    for (int i = 0; i < kNumJoints; ++i) (*u)[i] = std::clamp((*u)[i], -qd_max[i], qd_max[i]);
  } else if (mode == SpeedLimitMode::kScale) {
    *u /= worst;
    // Guard the rounding of the division: the worst joint sits exactly at its limit.
    for (int i = 0; i < kNumJoints; ++i) (*u)[i] = std::clamp((*u)[i], -qd_max[i], qd_max[i]);
  }
  return over;
}

KinematicController::KinematicController(const ur::UrModel& model, const CommonOptions& common,
                                         FeedForward feedforward)
    : model_(model), common_(common), feedforward_(std::move(feedforward)), data_(model_) {
  std::string why;
  if (!model_.IsValid(&why)) throw std::invalid_argument(why);
  if (!common_.IsValid(&why)) throw std::invalid_argument(why);
}

void KinematicController::Reset() { feedforward_.Reset(); }

void KinematicController::SetWeights(const Network& /*actor*/, const Network& /*critic*/) {
  throw std::invalid_argument(
      "weights: expected a controller with actor and critic networks, "
      "got '" +
      std::string(name()) + "'");
}

StepStatus KinematicController::Step(int k, const Vector6d& q, const Vector3d& x_d,
                                     const Vector3d& x_d_next, StepOutput* out,
                                     const ReferenceAhead* ahead) {
  out->u.setZero();
  out->u_raw.setZero();
  out->clamped = false;
  out->limited_joints = 0;
  out->filter_flags = 0;
  if (!q.allFinite() || !x_d.allFinite() || !x_d_next.allFinite() ||
      (ahead && (!ahead->x_d.allFinite() || !ahead->x_d_next.allFinite()))) {
    out->status = StepStatus::kNonFiniteInput;
    return out->status;
  }
  if (lookahead_periods() > 0 && !ahead) {
    out->status = StepStatus::kMissingLookahead;
    return out->status;
  }
  ahead_ = ahead;
  ur::ComputeKinematics(model_, q, &data_);
  out->x = data_.p_BE;
  out->J = data_.J_position;
  out->e = x_d - out->x;
  out->G = x_d_next - x_d;
  feedforward_.Compute(k, out->J, out->G, &out->u_d);
  out->q_pred = q;
  out->e_pred = out->e;
  out->G_pred = out->G;
  ComputeCommand(k, out);
  ahead_ = nullptr;
  if (!out->u_raw.allFinite()) {
    out->u.setZero();
    out->u_plant.setZero();
    out->u_acting.setZero();
    out->status = StepStatus::kNonFiniteOutput;
    return out->status;
  }
  out->u = out->u_raw;
  out->limited_joints = ApplySpeedLimits(common_.speed_limit_mode, model_.qd_max_rad_s, &out->u);
  out->clamped = out->limited_joints > 0 && common_.speed_limit_mode != SpeedLimitMode::kNone;
  const double T = common_.sample_time_s;
  out->u_plant = PlantSpeed(out->u);
  out->u_acting = out->u_plant;
  out->no_command_acting = false;
  out->e_next.noalias() = out->e + out->G - T * out->J * out->u_plant;
  const Vector6d u_e = out->u_d - out->u;
  out->psi = 0.5 * (out->e.dot(common_.Q * out->e) + u_e.dot(common_.R * u_e));
  AfterCommand(k, out);
  out->status = StepStatus::kOk;
  return out->status;
}

}  // namespace lyapac::controller
