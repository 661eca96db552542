#include "testing/scenario_setup.h"

#include <stdexcept>
#include <utility>

#include "controller/registry.h"

namespace lyapac::bounds {

ScenarioSetUp::ScenarioSetUp(scenarios::Scenario scenario)
    : scenario_(std::make_shared<const scenarios::Scenario>(std::move(scenario))),
      reference_(controller::MakeTrajectory(scenario_->reference)) {}

controller::FeedForward ScenarioSetUp::MakeFeedForward() const {
  const scenarios::Scenario& s = *scenario_;
  return controller::FeedForward(s.feedforward, s.model, *reference_, s.common.sample_time_s,
                                 s.num_steps(), s.q0, s.common.pinv_rel_tol);
}

ControllerFactory ScenarioSetUp::Factory(const std::string& name) const {
  // The factory keeps the scenario alive (controllers built from it may outlive this object).
  return [scenario = scenario_, name] {
    return controller::MakeController(*scenario, name.empty() ? scenario->controller : name);
  };
}

LyapunovRegion ScenarioSetUp::Region(double half_width_rad, double error_min_m,
                                     double error_max_m) const {
  LyapunovRegion r = LyapunovRegion::AroundJoints(scenario_->q0, half_width_rad);
  r.reference = scenario_->reference;
  r.duration_s = scenario_->duration_s;
  r.error_min_m = error_min_m;
  r.error_max_m = error_max_m;
  return r;
}

NamedRun ScenarioSetUp::Simulate(const ControllerFactory& make) const {
  std::unique_ptr<controller::KinematicController> c = make();
  if (!c) throw std::invalid_argument("Simulate: expected a controller, got a null factory result");
  c->Reset();
  NamedRun run;
  run.controller = std::string(c->name());
  run.result = controller::Simulate(*reference_, c.get(), scenario_->simulation());
  return run;
}

}  // namespace lyapac::bounds
