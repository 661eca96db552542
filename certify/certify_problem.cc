// ProblemOf: the certificate's problem from a run, the region to prove over and the controller
// whose Lyapunov filter is certified, with that controller's run (seeds and run coverage).
#include <stdexcept>
#include <string>

#include "certify/certify.h"
#include "controller/lyapunov_filter.h"
#include "controller/registry.h"
#include "controller/simulation.h"
#include "controller/trajectory.h"

namespace lyapac::certify {

CertifyProblem ProblemOf(const controller::RunSpec& run, const lyapunov::RegionSpec& region,
                         const std::string& controller) {
  auto ctl = controller::MakeController(run, controller);
  const controller::LyapunovFilter* filter = ctl->lyapunov_filter();
  if (!filter) {
    throw std::invalid_argument("controller: expected a controller with a Lyapunov filter, got '" +
                                controller + "'");
  }
  CertifyProblem p;
  p.model = run.model;
  p.filter = filter->constants();
  p.q_min_rad = region.q_min_rad;
  p.q_max_rad = region.q_max_rad;
  p.sigma_min_m = region.sigma_min_m;
  p.error_max_m = region.error_max_m;
  p.reference = run.reference;
  p.duration_s = run.duration_s;
  // Its closed loop over duration_s from q0, as `lyapac simulate` runs it.
  const auto ref = controller::MakeTrajectory(run.reference);
  const controller::SimulationResult r = controller::Simulate(*ref, ctl.get(), run.simulation());
  p.run.reserve(r.steps.size());
  // The states the filter acted on (the predicted ones behind a latency), with the measured ‖e‖.
  for (const controller::StepRecord& s : r.steps)
    p.run.push_back({s.t, s.q_pred, s.e_pred_norm, s.e_norm});
  p.run_controller = controller;
  return p;
}

}  // namespace lyapac::certify
