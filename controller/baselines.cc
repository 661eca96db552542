#include "controller/baselines.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>

#include "controller/linalg.h"

namespace lyapac::controller {

void ClikOptions::Visit(OptionsArchive* a) { a->Number("gain_1_s", &gain_1_s); }

void DlsOptions::Visit(OptionsArchive* a) {
  a->Number("gain_1_s", &gain_1_s);
  a->Number("damping_m", &damping_m);
}

bool ClikOptions::IsValid(std::string* why) const {
  if (!(gain_1_s >= 0.0) || !std::isfinite(gain_1_s)) {
    if (why) *why = "clik.gain_1_s: expected a finite value >= 0, got " + std::to_string(gain_1_s);
    return false;
  }
  return true;
}

bool DlsOptions::IsValid(std::string* why) const {
  if (!(gain_1_s >= 0.0) || !std::isfinite(gain_1_s)) {
    if (why) *why = "dls.gain_1_s: expected a finite value >= 0, got " + std::to_string(gain_1_s);
    return false;
  }
  if (!(damping_m > 0.0) || !std::isfinite(damping_m)) {
    if (why) *why = "dls.damping_m: expected a finite value > 0, got " + std::to_string(damping_m);
    return false;
  }
  return true;
}

ClikController::ClikController(const ur::UrModel& model, const CommonOptions& common,
                               FeedForward feedforward, const ClikOptions& options)
    : KinematicController(model, common, std::move(feedforward)), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
}

void ClikController::ComputeCommand(int /*k*/, StepOutput* out) {
  Matrix63d J_pinv;
  JacobianPseudoInverse(out->J, common_.pinv_rel_tol, &J_pinv);
  const Vector3d v = out->G / common_.sample_time_s + options_.gain_1_s * out->e;
  out->u_raw.noalias() = J_pinv * v;
}

DlsController::DlsController(const ur::UrModel& model, const CommonOptions& common,
                             FeedForward feedforward, const DlsOptions& options)
    : KinematicController(model, common, std::move(feedforward)), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
}

void DlsController::ComputeCommand(int /*k*/, StepOutput* out) {
  const Vector3d v = out->G / common_.sample_time_s + options_.gain_1_s * out->e;
  const double mu2 = options_.damping_m * options_.damping_m;
  const Matrix3d A = out->J * out->J.transpose() + mu2 * Matrix3d::Identity();
  const Vector3d w = A.llt().solve(v);
  out->u_raw.noalias() = out->J.transpose() * w;
}

}  // namespace lyapac::controller
