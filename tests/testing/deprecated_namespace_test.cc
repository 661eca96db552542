// The deprecated alias lyapac::testing = lyapac::bounds: code written against the old namespace
// still compiles and means the same entities.
#include <gtest/gtest.h>

#include <type_traits>
#include <vector>

#include "testing/matchers.h"

namespace {

static_assert(std::is_same_v<lyapac::testing::LyapunovRegion, lyapac::bounds::LyapunovRegion>);
static_assert(
    std::is_same_v<lyapac::testing::ControllerFactory, lyapac::bounds::ControllerFactory>);

TEST(BoundsNamespace, TheDeprecatedTestingAliasStillNamesTheMatchers) {
  std::vector<lyapac::controller::StepRecord> steps(3);
  for (auto& s : steps) s.e_norm = 1e-4;
  EXPECT_THAT(steps, lyapac::testing::StaysInsideUubBall(1e-3));
  EXPECT_TRUE(lyapac::testing::CheckUubBall(steps, 1e-3).holds());
}

}  // namespace
