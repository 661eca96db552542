#pragma once
/// The typed specs algorithms take (CONTRIBUTING.md, "Specs inside, files at the edge"): the
/// plant of a run and the run itself. A scenario file is read into them once, at the edge
/// (scenarios/scenario.h, by cli/ and reports/); below that, a number travels as its type from
/// the file to its last consumer and nothing reads the file again.

#include <cstdint>

#include "controller/controller.h"
#include "controller/feedforward.h"
#include "controller/options.h"
#include "controller/simulation.h"
#include "controller/trajectory.h"
#include "ur/actuator.h"
#include "ur/model.h"
#include "ur/types.h"

namespace lyapac::controller {

/// The plant and its cost: the arm (kinematics, joint limits, base frame, tool) and the sample
/// time and weights that every controller, solver and check of a run share.
struct PlantSpec {
  ur::UrModel model;
  CommonOptions common;  ///< T (eq. 1), Q and R (eq. 5), speed limiting, J⁺ tolerance
  /// What the command goes through to the joints (ur/actuator.h; scenario key plant.actuator).
  /// exact: q(k+1) = q(k) + T u(k) (eq. 1).
  ur::ActuatorModel actuator;
};

/// A closed-loop run: the plant, the start q(0), the reference and its feed-forward rule, the
/// duration, the seed of every random draw (the networks' initial weights among them) and the
/// options of every registered controller.
struct RunSpec : PlantSpec {
  Vector6d q0 = Vector6d::Zero();
  TrajectoryOptions reference;
  FeedForwardRule feedforward = FeedForwardRule::kJacobianPinv;
  double duration_s = 20.0;
  std::uint64_t seed = 1;
  ControllerOptions options;  ///< every registered section (controller/registry.h)

  /// round(duration_s / T) (controller::NumSteps).
  int num_steps() const;
  /// The simulation of this run (controller/simulation.h): duration, q(0), the actuator, the
  /// seed of its noise.
  SimulationOptions simulation() const;
  /// Throws std::invalid_argument naming the first invalid field: duration, model, T, Q, R, q(0)
  /// inside the joint limits, the reference, every controller's options.
  void Validate() const;
};

}  // namespace lyapac::controller
