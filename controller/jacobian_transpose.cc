#include "controller/jacobian_transpose.h"

#include <cmath>
#include <stdexcept>

namespace lyapac::controller {

bool JacobianTransposeOptions::IsValid(std::string* why) const {
  if (!(gain >= 0.0) || !std::isfinite(gain)) {
    if (why) *why = "jt.gain: expected a finite value >= 0, got " + std::to_string(gain);
    return false;
  }
  return true;
}

void JacobianTransposeOptions::Visit(OptionsArchive* a) { a->Number("gain", &gain); }

JacobianTransposeController::JacobianTransposeController(const ur::UrModel& model,
                                                         const CommonOptions& common,
                                                         FeedForward feedforward,
                                                         const JacobianTransposeOptions& options)
    : KinematicController(model, common, std::move(feedforward)), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
}

void JacobianTransposeController::ComputeCommand(int /*k*/, StepOutput* out) {
  out->u_raw.noalias() = out->u_d + options_.gain * (out->J.transpose() * out->e);
}

}  // namespace lyapac::controller
