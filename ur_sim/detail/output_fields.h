#pragma once
// Internal to ur_sim (not public API): the value of every RTDE output field the simulator
// serves (all of ur_io/rtde/fields.h's outputs for the reported version), modelled from the
// arm's state, reflected from the I/O image, or a documented constant (README "RTDE fields").

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "ur/kinematics.h"
#include "ur/model.h"
#include "ur_io/rtde/codec.h"
#include "ur_sim/detail/io_state.h"
#include "ur_sim/ur_sim.h"

namespace lyapac::ur_sim::detail {

// How a field gets its value.
enum class FieldKind {
  kModelled,   // from the simulated arm's state (or exact in the model, e.g. tcp_offset = 0)
  kReflected,  // from the I/O image: RTDE inputs and script register writes
  kConstant,   // a documented constant (not modelled)
};
// "modelled", "reflected", "constant".
std::string_view ToString(FieldKind kind);

// What FieldValue needs besides the state: the I/O image, the model (elbow kinematics) and
// the control rate. One per RTDE server. Threads: event-loop thread only.
class FieldContext {
 public:
  FieldContext(const IoState* io, ur::ModelType model, double rate_hz);
  // With the simulator's arm (SimModel(options): calibrated with --calibration), so that
  // elbow_position follows the calibrated chain as the TCP outputs do.
  FieldContext(const IoState* io, const ur::UrModel& model, double rate_hz);
  const IoState& io() const { return *io_; }
  double rate_hz() const { return rate_hz_; }
  // Elbow joint origin and its velocity in the base frame at state s (cached per step).
  void Elbow(const SimState& s, std::array<double, 3>* p, std::array<double, 3>* v);

 private:
  const IoState* const io_;
  const ur::UrModel model_;
  ur::Ur10Data data_;
  double rate_hz_;
  std::uint64_t cached_step_ = ~std::uint64_t{0};
  double cached_time_ = -1.0;
  std::array<double, 3> elbow_p_{}, elbow_v_{};
};

// Where one output field of a recipe takes its value from.
struct OutField {
  enum class Source : std::uint8_t {
    kTimestamp,
    kTargetQ,
    kActualQ,
    kTargetQd,
    kActualQd,
    kTargetQdd,
    kTcpPose,
    kTcpSpeed,
    kRobotMode,
    kJointMode,
    kSafetyMode,
    kRuntimeState,
    kRobotStatusBits,
    kSafetyStatusBits,
    kSpeedFraction,
    kSpeedScaling,
    kControlStep,
    kToolAccelerometer,
    kElbowPosition,
    kElbowVelocity,
    kTargetExecutionTime,
    kTimeScaleSource,
    kToolMode,
    kPowerVoltage,
    kPowerVoltage6,
    kRobotCurrent,
    kDigitalOutputBits,
    kConfigurableOutputBits,
    kAnalogIoTypes,
    kAnalogOutput0,
    kAnalogOutput1,
    kOutputBitWord,
    kInputBitWord,
    kOutputBit,
    kInputBit,
    kOutputInt,
    kInputInt,
    kOutputDouble,
    kInputDouble,
    kConstant,
  };
  Source source = Source::kConstant;
  int index = 0;                                 // register index or first bit of a word
  const ur_io::rtde::Value* constant = nullptr;  // kConstant
  FieldContext* context = nullptr;
};

// The field of an RTDE output name for a controller of version v; nullopt for a name UR does
// not define or one gated out for v (the setup reply is then NOT_FOUND).
std::optional<OutField> ServedField(std::string_view name, const ur_io::rtde::ControllerVersion& v,
                                    FieldContext* context);

// The value of a field in state s, whose tool pose and twist (base frame) are given.
ur_io::rtde::Value FieldValue(const OutField& f, const SimState& s,
                              const std::array<double, 6>& pose,
                              const std::array<double, 6>& tcp_speed);

// One served field as documented in the README: name (register ranges as "..._X"), how it
// gets its value, and the value or rule with its justification.
struct FieldDoc {
  std::string_view name;
  FieldKind kind;
  std::string_view note;
};
// Every field the simulator serves, in dictionary order.
const std::vector<FieldDoc>& FieldDocs();

}  // namespace lyapac::ur_sim::detail
