#pragma once
// A calibration of the size real arms have, for the UR tests (calibration_test, ik_test): every
// origin of the model's nominal chain moved by up to 2 mm and turned by up to 2 mrad about each
// axis, drawn from rng.
#include <random>

#include "ur/calibration.h"
#include "ur/model.h"

namespace lyapac::ur::testing {

inline Calibration PerturbedCalibration(const UrModel& nominal, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> len(-0.002, 0.002), ang(-0.002, 0.002);
  Calibration c = CalibrationFromDh(nominal);
  for (JointOrigin& o : c.joints) {
    for (int k = 0; k < 3; ++k) {
      o.xyz_m[k] += len(rng);
      o.rpy_rad[k] += ang(rng);
    }
  }
  c.hash = "calib_test";
  c.source = "test";
  return c;
}

}  // namespace lyapac::ur::testing
