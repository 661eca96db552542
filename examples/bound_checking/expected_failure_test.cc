// Expected to fail (ctest checks that it does, and what it prints): the controller with the
// error's sign flipped pushes the arm away, so V = ½eᵀQe grows; DecreasesLyapunovOn must say so
// with the numbers and the worst state's file.
#include <gtest/gtest.h>

#include "my_controller.h"
#include "testing/matchers.h"

namespace {

TEST(MyController, FlippedSignDecreasesLyapunov) {
  const auto reference = lyapac::controller::MakeTrajectory({});
  lyapac::Vector6d q0;
  q0 << 0.0, -1.2, 1.3, -1.6, -1.57, 0.3;
  my::MyControllerOptions bug;
  bug.flipped_sign = true;
  lyapac::bounds::LyapunovDecreaseOptions budget;
  budget.samples = 400;
  const lyapac::bounds::ControllerFactory make = [&] {
    return my::MakeMyController(*reference, q0, bug);
  };
  EXPECT_THAT(make, lyapac::bounds::DecreasesLyapunovOn(
                        lyapac::bounds::LyapunovRegion::AroundJoints(q0, 0.2), budget));
}

}  // namespace
