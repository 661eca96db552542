#include "controller/spec.h"

#include <stdexcept>
#include <string>

#include "controller/simulation.h"

namespace lyapac::controller {

int RunSpec::num_steps() const { return NumSteps(duration_s, common.sample_time_s); }

SimulationOptions RunSpec::simulation() const {
  SimulationOptions o;
  o.duration_s = duration_s;
  o.q0 = q0;
  o.actuator = actuator;
  o.actuator_seed = seed;
  return o;
}

void RunSpec::Validate() const {
  auto fail = [](const std::string& field, const std::string& msg) {
    throw std::invalid_argument(field + ": " + msg);
  };
  std::string why;
  if (!(duration_s > 0.0))
    fail("duration_s", "expected a value > 0, got " + std::to_string(duration_s));
  if (!model.IsValid(&why)) throw std::invalid_argument(why);
  if (!common.IsValid(&why)) throw std::invalid_argument(why);
  if (num_steps() < 1) {
    fail("duration_s",
         "expected at least one sample time (" + std::to_string(common.sample_time_s) + " s)");
  }
  if (!q0.allFinite()) fail("initial_joint_positions_rad", "expected finite values");
  for (int i = 0; i < kNumJoints; ++i) {
    if (q0[i] < model.q_min_rad[i] || q0[i] > model.q_max_rad[i]) {
      fail("initial_joint_positions_rad[" + std::to_string(i) + "]",
           "expected a value within the joint limits [" + std::to_string(model.q_min_rad[i]) +
               ", " + std::to_string(model.q_max_rad[i]) + "], got " + std::to_string(q0[i]));
    }
  }
  if (!reference.IsValid(&why)) throw std::invalid_argument(why);
  if (!actuator.IsValid(&why)) throw std::invalid_argument(why);
  options.Validate();
}

}  // namespace lyapac::controller
