// The user's bound-checking suite: their controller must make V = ½eᵀQe decrease near the home
// pose, track the paper's ellipse into a 1 mm ball and stay, and be within 25 % of the optimum
// over a short horizon. Each matcher prints its numbers and a counterexample file on failure.
#include "my_controller.h"

#include <gtest/gtest.h>

#include "controller/simulation.h"
#include "testing/matchers.h"
#include "ur/model.h"

namespace {

using lyapac::bounds::DecreasesLyapunovOn;
using lyapac::bounds::HasOptimalityGapBelow;
using lyapac::bounds::StaysInsideUubBall;

struct MyControllerTest : ::testing::Test {
  MyControllerTest() : reference(lyapac::controller::MakeTrajectory({})) {
    q0 << 0.0, -1.2, 1.3, -1.6, -1.57, 0.3;  // a pose away from singularities
  }
  lyapac::bounds::ControllerFactory Factory(my::MyControllerOptions o = {}) const {
    return [this, o] { return my::MakeMyController(*reference, q0, o); };
  }
  std::unique_ptr<lyapac::controller::Trajectory> reference;
  lyapac::Vector6d q0;
};

TEST_F(MyControllerTest, DecreasesLyapunovNearHome) {
  lyapac::bounds::LyapunovRegion region =
      lyapac::bounds::LyapunovRegion::AroundJoints(q0, 0.2);  // 1 cm ≤ ‖e‖ ≤ 5 cm
  lyapac::bounds::LyapunovDecreaseOptions budget;
  budget.samples = 1000;
  EXPECT_THAT(Factory(), DecreasesLyapunovOn(region, budget));
}

TEST_F(MyControllerTest, TracksTheEllipseIntoAOneMillimetreBall) {
  auto c = Factory()();
  lyapac::controller::SimulationOptions sim;
  sim.duration_s = 5.0;
  sim.q0 = q0;
  EXPECT_THAT(lyapac::controller::Simulate(*reference, c.get(), sim), StaysInsideUubBall(1e-3));
}

TEST_F(MyControllerTest, WithinAQuarterOfTheOptimumOverAShortHorizon) {
  lyapac::bounds::GapHorizon horizon;
  horizon.scenario.model = lyapac::ur::MakeUr10();
  horizon.scenario.q0 = q0;
  horizon.scenario.feedforward = lyapac::controller::FeedForwardRule::kZero;
  horizon.horizon_s = 0.1;
  EXPECT_THAT(Factory(), HasOptimalityGapBelow(0.25, horizon));
}

}  // namespace
