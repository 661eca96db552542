// ProblemFromScenario: the certificate's problem from a scenario's ac_certified: and
// certificate: sections, and the run of its ac-certified (seeds and run coverage).
#include <string>

#include "controller/lyapunov_filter.h"
#include "controller/simulation.h"
#include "controller/trajectory.h"
#include "scenarios/scenario.h"
#include "certify/certify.h"

namespace lyapac::certify {

namespace {

// The scenario's ac-certified over duration_s from q0, as `lyapac simulate` runs it.
std::vector<RunState> AcCertifiedRun(const scenarios::Scenario& sc) {
  auto ctl = scenarios::MakeController(sc, "ac-certified");
  const auto ref = controller::MakeTrajectory(sc.reference);
  controller::SimulationOptions o;
  o.duration_s = sc.duration_s;
  o.q0 = sc.q0;
  const controller::SimulationResult r = controller::Simulate(*ref, ctl.get(), o);
  std::vector<RunState> run;
  run.reserve(r.steps.size());
  for (const controller::StepRecord& s : r.steps) run.push_back({s.t, s.q, s.e_norm});
  return run;
}

}  // namespace

CertifyProblem ProblemFromScenario(const scenarios::Scenario& sc) {
  CertifyProblem p;
  p.model = sc.model;
  const controller::LyapunovFilter filter(sc.model, sc.common.sample_time_s, sc.common.Q,
                                          sc.common.R, sc.ac_certified.filter);
  p.filter = filter.constants();
  p.q_min_rad = sc.certificate.q_min_rad;
  p.q_max_rad = sc.certificate.q_max_rad;
  p.sigma_min_m = sc.certificate.sigma_min_m;
  p.error_max_m = sc.certificate.error_max_m;
  p.reference = sc.reference;
  p.duration_s = sc.duration_s;
  p.run = AcCertifiedRun(sc);
  p.run_controller = "ac-certified";
  return p;
}

}  // namespace lyapac::certify
