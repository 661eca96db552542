// A user's suite with `using namespace lyapac;`: with the deprecated alias dropped
// (LYAPAC_NO_DEPRECATED_TESTING_NAMESPACE), `testing::` is GoogleTest's and the matchers are in
// `bounds::`. Compiling this file is most of the test.
#define LYAPAC_NO_DEPRECATED_TESTING_NAMESPACE
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "testing/matchers.h"

using namespace lyapac;

namespace {

TEST(BoundsNamespace, UsingNamespaceLyapacLeavesTestingToGoogleTest) {
  std::vector<controller::StepRecord> steps(3);
  for (controller::StepRecord& s : steps) s.e_norm = 1e-4;
  // Unqualified testing:: is GoogleTest's (it was ambiguous with lyapac::testing).
  EXPECT_THAT(steps, bounds::StaysInsideUubBall(1e-3));
  EXPECT_THAT(std::string("lyapac::bounds"), testing::HasSubstr("bounds"));
  EXPECT_EQ(testing::PrintToString(bounds::ControllerFactory()), "an empty controller factory");
}

}  // namespace
