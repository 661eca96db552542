#include <gtest/gtest.h>

#include "ur_io/rtde/fields.h"

namespace lyapac::ur_io::rtde {
namespace {

TEST(RtdeFields, KnowsTheDocumentedOutputsAndRegisters) {
  EXPECT_EQ(OutputFieldType("timestamp"), DataType::kDouble);
  EXPECT_EQ(OutputFieldType("actual_q"), DataType::kVector6d);
  EXPECT_EQ(OutputFieldType("joint_mode"), DataType::kVector6Int32);
  EXPECT_EQ(OutputFieldType("runtime_state"), DataType::kUint32);
  EXPECT_EQ(OutputFieldType("actual_digital_input_bits"), DataType::kUint64);
  EXPECT_EQ(OutputFieldType("elbow_position"), DataType::kVector3d);
  EXPECT_EQ(OutputFieldType("output_int_register_0"), DataType::kInt32);
  EXPECT_EQ(OutputFieldType("output_double_register_47"), DataType::kDouble);
  EXPECT_EQ(OutputFieldType("output_bit_register_64"), DataType::kBool);
  EXPECT_FALSE(OutputFieldType("output_double_register_48").has_value());
  EXPECT_FALSE(OutputFieldType("output_bit_register_63").has_value());
  EXPECT_FALSE(OutputFieldType("output_int_register_01").has_value());
  EXPECT_FALSE(OutputFieldType("output_int_register_").has_value());
  EXPECT_FALSE(OutputFieldType("actual_q ").has_value());
  EXPECT_FALSE(OutputFieldType("input_int_register_0").has_value());
}

TEST(RtdeFields, KnowsTheDocumentedInputs) {
  EXPECT_EQ(InputFieldType("speed_slider_mask"), DataType::kUint32);
  EXPECT_EQ(InputFieldType("standard_digital_output"), DataType::kUint8);
  EXPECT_EQ(InputFieldType("external_force_torque"), DataType::kVector6d);
  EXPECT_EQ(InputFieldType("input_int_register_24"), DataType::kInt32);
  EXPECT_EQ(InputFieldType("input_double_register_0"), DataType::kDouble);
  EXPECT_EQ(InputFieldType("input_bit_register_127"), DataType::kBool);
  EXPECT_FALSE(InputFieldType("input_bit_register_128").has_value());
  EXPECT_FALSE(InputFieldType("actual_q").has_value());
}

TEST(RtdeFields, EnumerationsHaveTheDashboardSpelling) {
  EXPECT_EQ(ToString(RobotMode::kRunning), "RUNNING");
  EXPECT_EQ(static_cast<int>(RobotMode::kRunning), 7);
  EXPECT_EQ(ToString(SafetyMode::kProtectiveStop), "PROTECTIVE_STOP");
  EXPECT_EQ(static_cast<int>(SafetyMode::kProtectiveStop), 3);
  EXPECT_EQ(ToString(RuntimeState::kPlaying), "PLAYING");
  EXPECT_EQ(static_cast<unsigned>(RuntimeState::kPlaying), 2u);
}

}  // namespace
}  // namespace lyapac::ur_io::rtde
