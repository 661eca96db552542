#pragma once
/// A scenario made ready for the lyapac::testing checks (testing/checks.h, testing/matchers.h):
/// the reference it tracks, the feed-forward a user's controller of it needs, factories of its
/// registered controllers, the Lyapunov region around its start with its reference, and a
/// named closed-loop run. Replaces the 7-argument controller::FeedForward constructor and
/// `region.reference = scenario.reference` written by hand.

#include <memory>
#include <string>

#include "controller/feedforward.h"
#include "controller/simulation.h"
#include "controller/trajectory.h"
#include "scenarios/scenario.h"
#include "testing/checks.h"

namespace lyapac::bounds {

/// A closed-loop run with the name of the controller that made it (what StaysInsideUubBall
/// prints; controller::SimulationResult does not record the name).
struct NamedRun {
  std::string controller;
  controller::SimulationResult result;
};

/// A scenario and its reference, shared by every factory and feed-forward made from it (they
/// hold the reference by reference, so it lives as long as the longest of them).
class ScenarioSetUp {
 public:
  /// Takes the scenario as loaded (scenarios::LoadScenario); throws std::invalid_argument
  /// naming the field when its reference is invalid.
  explicit ScenarioSetUp(scenarios::Scenario scenario);

  const scenarios::Scenario& scenario() const { return *scenario_; }
  const controller::Trajectory& reference() const { return *reference_; }

  /// The feed-forward of the scenario's rule, model, reference, T, steps, q0 and pseudo-inverse
  /// tolerance, for a user's controller (controller::FeedForward's 7 arguments).
  controller::FeedForward MakeFeedForward() const;
  /// A factory of the scenario's registered controller `name` ("" : the scenario's own); throws
  /// std::invalid_argument naming an unknown controller when called.
  ControllerFactory Factory(const std::string& name = "") const;
  /// LyapunovRegion::AroundJoints(q0, half_width_rad) with the scenario's reference and
  /// duration [s], and ‖e‖ in [error_min_m, error_max_m] [m].
  LyapunovRegion Region(double half_width_rad, double error_min_m = 0.01,
                        double error_max_m = 0.05) const;
  /// The scenario's closed loop (its simulation options) with a fresh controller of `make`.
  NamedRun Simulate(const ControllerFactory& make) const;

 private:
  std::shared_ptr<const scenarios::Scenario> scenario_;
  std::shared_ptr<const controller::Trajectory> reference_;
};

}  // namespace lyapac::bounds
