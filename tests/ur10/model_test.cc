#include "ur10/model.h"

#include <gtest/gtest.h>

namespace lyapac::ur10 {
namespace {

TEST(Ur10Model, NamesRoundTrip) {
  for (ModelType t : {ModelType::kUr10, ModelType::kUr10e}) {
    EXPECT_EQ(ModelTypeFromString(ToString(t)), t);
  }
  for (BaseFrame f : {BaseFrame::kBase, BaseFrame::kBaseLink}) {
    EXPECT_EQ(BaseFrameFromString(ToString(f)), f);
  }
}

TEST(Ur10Model, UnknownNamesAreRejectedWithTheValue) {
  try {
    ModelTypeFromString("ur5");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("robot.model"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("ur5"), std::string::npos);
  }
  EXPECT_THROW(BaseFrameFromString("world"), std::invalid_argument);
}

TEST(Ur10Model, ValidationNamesTheField) {
  Ur10Model m = MakeUr10();
  std::string why;
  EXPECT_TRUE(m.IsValid(&why)) << why;
  m.qd_max_rad_s[2] = 0.0;
  EXPECT_FALSE(m.IsValid(&why));
  EXPECT_NE(why.find("qd_max[2]"), std::string::npos) << why;
  m = MakeUr10();
  m.T_flange_tool(0, 0) = 2.0;
  EXPECT_FALSE(m.IsValid(&why));
  EXPECT_NE(why.find("robot.tool"), std::string::npos) << why;
}

TEST(Ur10Model, SpeedLimitsAreTheUrValues) {
  const Ur10Model m = MakeUr10();
  EXPECT_NEAR(m.qd_max_rad_s[0], 2.0943951, 1e-6);  // 120 deg/s
  EXPECT_NEAR(m.qd_max_rad_s[5], 3.1415927, 1e-6);  // 180 deg/s
}

}  // namespace
}  // namespace lyapac::ur10
