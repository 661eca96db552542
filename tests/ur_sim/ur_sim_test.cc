#include "ur_sim/ur_sim.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "tests/ur_sim/test_support.h"
#include "ur_io/dashboard/dashboard.h"
#include "ur_io/rtde/fields.h"

namespace lyapac::ur_sim {
namespace {

using lyapac::ur_sim::testing::Get;
using lyapac::ur_sim::testing::GetInt;
using lyapac::ur_sim::testing::GetVec;
using lyapac::ur_sim::testing::ReceiveUntil;
using lyapac::ur_sim::testing::ScriptConnection;
using lyapac::ur_sim::testing::StartSim;
using lyapac::ur_sim::testing::WaitForLog;
using ur_io::rtde::RtdeClient;

// Simulator tests that start from a finished RTDE handshake.
using UrSimStreaming = testing::StreamingSimTest;
// Fault tests: a simulator with a fault plan, streaming.
using UrSimFaults = testing::StreamingSimTest;

// Raw request/reply over a socket, for byte sequences our client does not produce.
std::vector<std::uint8_t> RawExchange(ur_io::net::Socket& s, const std::vector<std::uint8_t>& req) {
  std::string why;
  EXPECT_EQ(ur_io::net::SendAll(s, req, 1.0, &why), ur_io::net::IoStatus::kOk) << why;
  std::vector<std::uint8_t> buf;
  std::array<std::uint8_t, 4096> chunk;
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (std::chrono::steady_clock::now() < deadline) {
    ur_io::rtde::FrameView f;
    std::size_t used = 0;
    if (ur_io::rtde::NextFrame(buf, &f, &used, &why) == ur_io::rtde::FrameStatus::kOk) {
      return std::vector<std::uint8_t>(buf.begin(), buf.begin() + used);
    }
    std::size_t got = 0;
    if (ur_io::net::RecvSome(s, chunk, 0.5, &got, &why) == ur_io::net::IoStatus::kOk) {
      buf.insert(buf.end(), chunk.begin(), chunk.begin() + got);
    }
  }
  ADD_FAILURE() << "no reply";
  return {};
}

// PY: V(2) -> v -> O(freq, names) -> I(names) -> S -> loop {U out; U in} -> P.
TEST(UrSim, AnswersThePythonClientHandshakeAndStreamsAtTheRate) {
  auto sim = StartSim();
  RtdeClient c;
  std::string why;
  ASSERT_TRUE(c.Connect("127.0.0.1", sim->rtde_port(), &why)) << why;
  ASSERT_TRUE(c.NegotiateProtocol(&why)) << why;
  EXPECT_EQ(c.protocol(), 2);
  ur_io::rtde::ControllerVersion v;
  ASSERT_TRUE(c.GetControllerVersion(&v, &why)) << why;
  EXPECT_EQ(v.major, 3u);
  ur_io::rtde::Recipe out, in;
  ASSERT_TRUE(c.SetupOutputs({"timestamp", "actual_q", "actual_TCP_pose"}, 125.0, &out, &why))
      << why;
  EXPECT_EQ(out.id, 1);
  EXPECT_EQ(out.types[2], ur_io::rtde::DataType::kVector6d);
  ASSERT_TRUE(c.SetupInputs({"input_double_register_24", "input_int_register_24"}, &in, &why))
      << why;
  EXPECT_EQ(in.id, 1);
  ASSERT_TRUE(c.Start(&why)) << why;
  double last_t = -1.0;
  for (int i = 0; i < 20; ++i) {
    ur_io::rtde::DataPackage p;
    int skipped = 0;
    ASSERT_EQ(c.ReceiveLatest(1.0, &p, &skipped, &why), RtdeClient::Receive::kData) << why;
    double t = Get(p, out, "timestamp");
    if (last_t >= 0.0) {
      // Timestamps advance by whole control periods (several when packages were coalesced).
      double periods = (t - last_t) * 125.0;
      EXPECT_NEAR(periods, std::round(periods), 1e-6);
      EXPECT_GE(std::round(periods), 1.0);
    }
    last_t = t;
    std::vector<ur_io::rtde::Value> values = {0.5 * i, std::int32_t{i}};
    ASSERT_TRUE(c.SendInputs(in, values, &why)) << why;
  }
  // q = 0: the flange sits at (a2 + a3, -(d4 + d6), d1 - d5) in the controller's base frame
  // (ur-interface.md §5.2).
  ur_io::rtde::DataPackage p;
  ASSERT_TRUE(ReceiveUntil(
      &c, 1.0, [](const auto&) { return true; }, &p));
  std::array<double, 6> pose = GetVec(p, out, "actual_TCP_pose");
  EXPECT_NEAR(pose[0], -1.1843, 1e-9);
  EXPECT_NEAR(pose[1], -0.256141, 1e-9);
  EXPECT_NEAR(pose[2], 0.0116, 1e-9);
  EXPECT_NEAR(pose[3], 1.570796, 1e-6);
  ASSERT_TRUE(c.Pause(&why)) << why;
}

// URCL: V(2) -> v -> O -> S, read >= 2 x frequency packages -> P -> I -> S.
TEST(UrSim, AnswersTheUrClientLibrarySequenceAtFiveHundredHertz) {
  UrSim::Options o;
  o.rate_hz = 500.0;
  o.model = ur::ModelType::kUr10e;
  auto sim = StartSim(o);
  RtdeClient c;
  std::string why;
  ASSERT_TRUE(c.Connect("127.0.0.1", sim->rtde_port(), &why) && c.NegotiateProtocol(&why)) << why;
  ur_io::rtde::ControllerVersion v;
  ASSERT_TRUE(c.GetControllerVersion(&v, &why));
  EXPECT_GE(v.major, 5u);  // URCL picks 500 Hz from major >= 5
  ur_io::rtde::Recipe out, in;
  ASSERT_TRUE(c.SetupOutputs({"timestamp", "actual_q", "robot_mode"}, 500.0, &out, &why)) << why;
  ASSERT_TRUE(c.Start(&why)) << why;
  // 1000 packages of robot time (2 s): counted by timestamp, since a client that is late
  // reads several queued packages as one (ReceiveLatest); the 30 s wall-clock bound only
  // catches a simulator that stopped sending, it is not what is tested.
  double t_first = -1.0, t_last = -1.0;
  ASSERT_TRUE(ReceiveUntil(&c, 30.0, [&](const ur_io::rtde::DataPackage& p) {
    t_last = std::get<double>(p.values[0]);
    if (t_first < 0.0) t_first = t_last;
    return std::llround((t_last - t_first) * 500.0) >= 1000;
  }));
  ASSERT_TRUE(c.Pause(&why)) << why;
  ASSERT_TRUE(c.SetupInputs({"input_double_register_24"}, &in, &why)) << why;
  ASSERT_TRUE(c.Start(&why)) << why;
  ASSERT_TRUE(ReceiveUntil(&c, 1.0, [](const auto&) { return true; }));
}

// SDU ur_rtde: trailing commas, 20 input recipes over the same registers, a second
// connection; a different client asking for an owned register gets IN_USE.
TEST(UrSim, AnswersSduUrRtdeRecipesAndReportsInUseAcrossClients) {
  auto sim = StartSim();
  ur_io::net::Socket raw;
  std::string why;
  ASSERT_TRUE(ur_io::net::ConnectTcp("127.0.0.1", sim->rtde_port(), 1.0, &raw, &why)) << why;
  auto reply = RawExchange(raw, {0x00, 0x05, 0x56, 0x00, 0x02});
  EXPECT_EQ(reply, (std::vector<std::uint8_t>{0x00, 0x04, 0x56, 0x01}));
  // O(125, "timestamp,actual_q,") with SDU's trailing comma.
  std::string names = "timestamp,actual_q,";
  std::vector<std::uint8_t> o = {
      0, static_cast<std::uint8_t>(3 + 8 + names.size()), 0x4F, 0x40, 0x5F, 0x40, 0, 0, 0, 0, 0};
  o.insert(o.end(), names.begin(), names.end());
  reply = RawExchange(raw, o);
  ASSERT_GE(reply.size(), 4u);
  EXPECT_EQ(reply[3], 1);
  EXPECT_EQ(std::string(reply.begin() + 4, reply.end()), "DOUBLE,VECTOR6D");
  for (int id = 1; id <= 20; ++id) {
    std::string in = "input_int_register_0,input_double_register_0,";
    std::vector<std::uint8_t> req = {0, static_cast<std::uint8_t>(3 + in.size()), 0x49};
    req.insert(req.end(), in.begin(), in.end());
    reply = RawExchange(raw, req);
    ASSERT_GE(reply.size(), 4u);
    EXPECT_EQ(reply[3], id);
    EXPECT_EQ(std::string(reply.begin() + 4, reply.end()), "INT32,DOUBLE");
  }
  // A second client: outputs are shared freely, an owned input is IN_USE.
  RtdeClient other;
  ur_io::rtde::Recipe r;
  ASSERT_TRUE(other.Connect("127.0.0.1", sim->rtde_port(), &why) && other.NegotiateProtocol(&why));
  ASSERT_TRUE(other.SetupOutputs({"timestamp"}, 125.0, &r, &why)) << why;
  EXPECT_FALSE(other.SetupInputs({"input_double_register_0"}, &r, &why));
  EXPECT_NE(why.find("input_double_register_0 (IN_USE)"), std::string::npos) << why;
  ASSERT_TRUE(other.SetupInputs({"input_double_register_1"}, &r, &why)) << why;
  // Once the owner disconnects, the register is free again.
  raw.Close();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(other.SetupInputs({"input_double_register_0"}, &r, &why)) << why;
}

TEST(UrSim, ServesProtocolV1WithoutRecipeIdsAtTheFullRate) {
  auto sim = StartSim();
  RtdeClient::Options co;
  RtdeClient c(co);
  std::string why;
  ASSERT_TRUE(c.Connect("127.0.0.1", sim->rtde_port(), &why)) << why;
  // Ask for v1 directly over a raw exchange is covered by the codec; here: refuse v3, take v1.
  ur_io::net::Socket raw;
  ASSERT_TRUE(ur_io::net::ConnectTcp("127.0.0.1", sim->rtde_port(), 1.0, &raw, &why));
  auto reply = RawExchange(raw, {0x00, 0x05, 0x56, 0x00, 0x03});
  EXPECT_EQ(reply, (std::vector<std::uint8_t>{0x00, 0x04, 0x56, 0x00}));
  reply = RawExchange(raw, {0x00, 0x05, 0x56, 0x00, 0x01});
  EXPECT_EQ(reply, (std::vector<std::uint8_t>{0x00, 0x04, 0x56, 0x01}));
  std::string names = "timestamp";
  std::vector<std::uint8_t> o = {0, static_cast<std::uint8_t>(3 + names.size()), 0x4F};
  o.insert(o.end(), names.begin(), names.end());
  reply = RawExchange(raw, o);
  EXPECT_EQ(std::string(reply.begin() + 3, reply.end()), "DOUBLE");  // v1: no recipe id
  reply = RawExchange(raw, {0x00, 0x03, 0x53});
  EXPECT_EQ(reply, (std::vector<std::uint8_t>{0x00, 0x04, 0x53, 0x01}));
  reply = RawExchange(raw, {});
  EXPECT_EQ(reply.size(), 3u + 8u);  // timestamp only, no recipe id byte
  EXPECT_EQ(reply[2], 0x55);
}

// Every RTDE field is served now (issue 14); NOT_FOUND is for names UR does not define and
// for fields the reported version lacks (ft_raw_wrench: e-Series >= 5.9 only, CB3 here).
TEST(UrSim, AnswersNotFoundForUnknownAndGatedFieldsAndRefusesStartWithoutOutputs) {
  auto sim = StartSim();
  RtdeClient c;
  std::string why;
  ASSERT_TRUE(c.Connect("127.0.0.1", sim->rtde_port(), &why) && c.NegotiateProtocol(&why));
  EXPECT_FALSE(c.Start(&why));
  EXPECT_NE(why.find("refused START"), std::string::npos) << why;
  ur_io::rtde::Recipe r;
  EXPECT_FALSE(c.SetupOutputs({"timestamp", "bogus_field", "ft_raw_wrench"}, 125.0, &r, &why));
  EXPECT_NE(why.find("bogus_field (NOT_FOUND)"), std::string::npos) << why;
  EXPECT_NE(why.find("ft_raw_wrench (NOT_FOUND)"), std::string::npos) << why;
  EXPECT_FALSE(c.SetupInputs({"input_double_register_99"}, &r, &why));
  EXPECT_NE(why.find("NOT_FOUND"), std::string::npos) << why;
  EXPECT_FALSE(c.SetupOutputs({"timestamp"}, 1000.0, &r, &why));  // above the 125 Hz rate
  ASSERT_TRUE(c.SetupOutputs({"timestamp"}, 25.0, &r, &why)) << why;
  ASSERT_TRUE(c.Start(&why)) << why;
  // 25 Hz out of 125: consecutive packages are 5 periods apart.
  ur_io::rtde::DataPackage a, b;
  ASSERT_TRUE(ReceiveUntil(
      &c, 1.0, [](const auto&) { return true; }, &a));
  ASSERT_TRUE(ReceiveUntil(
      &c, 1.0, [](const auto&) { return true; }, &b));
  double periods = (Get(b, r, "timestamp") - Get(a, r, "timestamp")) * 125.0;
  EXPECT_NEAR(std::fmod(periods + 1e-6, 5.0), 0.0, 1e-5) << periods;
}

TEST(UrSim, ClosesAMalformedStreamAfterATextMessageWithTheReason) {
  auto sim = StartSim();
  ur_io::net::Socket raw;
  std::string why;
  ASSERT_TRUE(ur_io::net::ConnectTcp("127.0.0.1", sim->rtde_port(), 1.0, &raw, &why));
  auto reply = RawExchange(raw, {0x00, 0x03, 0x41});  // unknown type 'A'
  ur_io::rtde::FrameView f;
  ASSERT_TRUE(ur_io::rtde::ParseSingleFrame(reply, &f, &why)) << why;
  ur_io::rtde::TextMessage m;
  ASSERT_TRUE(ur_io::rtde::DecodeTextMessage(f, ur_io::rtde::kProtocolV1, &m, &why)) << why;
  EXPECT_NE(m.message.find("unknown package type"), std::string::npos) << m.message;
  std::array<std::uint8_t, 16> buf;
  std::size_t got = 0;
  EXPECT_EQ(ur_io::net::RecvSome(raw, buf, 1.0, &got, &why), ur_io::net::IoStatus::kClosed);
}

TEST_F(UrSimStreaming, RejectsAnInputPackageWithAWrongRecipeIdAndKeepsTheConnection) {
  ASSERT_NO_FATAL_FAILURE(StartStreaming());
  ur_io::rtde::Recipe in;
  ASSERT_TRUE(rtde_.SetupInputs({"input_int_register_24"}, &in, &why_)) << why_;
  ur_io::rtde::Recipe forged = in;
  forged.id = 9;
  std::vector<ur_io::rtde::Value> v = {std::int32_t{1}};
  ASSERT_TRUE(rtde_.SendInputs(forged, v, &why_));
  rtde_.text_messages().clear();
  ASSERT_TRUE(
      ReceiveUntil(&rtde_, 1.0, [&](const auto&) { return !rtde_.text_messages().empty(); }));
  EXPECT_NE(rtde_.text_messages().front().message.find("unknown recipe id 9"), std::string::npos);
  ASSERT_TRUE(ReceiveUntil(&rtde_, 0.5, [](const auto&) { return true; }));  // still streaming
}

// speedj: the leading axis ramps at a, then holds the speed; q integrates exactly.
TEST_F(UrSimStreaming, IntegratesSpeedjExactly) {
  ASSERT_NO_FATAL_FAILURE(StartStreaming());
  ASSERT_NO_FATAL_FAILURE(ConnectScript());
  ASSERT_TRUE(script_.Send("speedj([0.2,-0.1,0,0,0,0.05],2.0,10)\n"));
  ASSERT_TRUE(WaitForLog(*sim_, 1));
  ScriptLogEntry e = sim_->script_log()[0];
  ASSERT_TRUE(e.accepted) << e.error;
  ur_io::rtde::DataPackage p;
  ASSERT_TRUE(ReceiveUntil(
      &rtde_, 2.0,
      [&](const auto& pk) { return Get(pk, out_, "timestamp") > e.controller_time_s + 0.3; }, &p));
  double elapsed = Get(p, out_, "timestamp") - e.controller_time_s;
  const double tau = 0.2 / 2.0;  // leading axis 0 reaches 0.2 rad/s at 2 rad/s^2
  std::array<double, 6> q = GetVec(p, out_, "actual_q");
  std::array<double, 6> qd = GetVec(p, out_, "actual_qd");
  const double v[6] = {0.2, -0.1, 0, 0, 0, 0.05};
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(q[i], v[i] * (elapsed - tau) + 0.5 * v[i] * tau, 1e-12) << i;
    EXPECT_NEAR(qd[i], v[i], 1e-12) << i;
  }
  EXPECT_EQ(static_cast<ur_io::rtde::RuntimeState>(
                std::get<std::uint32_t>(p.values[out_.IndexOf("runtime_state")])),
            ur_io::rtde::RuntimeState::kPlaying);
}

// When t expires with no new command the joints decelerate at a and stop.
TEST_F(UrSimStreaming, StopsWhenSpeedjTimeExpires) {
  ASSERT_NO_FATAL_FAILURE(StartStreaming());
  ASSERT_NO_FATAL_FAILURE(ConnectScript());
  ASSERT_TRUE(script_.Send("speedj([0.2,0,0,0,0,0],10,0.05)\n"));
  ur_io::rtde::DataPackage p;
  ASSERT_TRUE(ReceiveUntil(
      &rtde_, 2.0,
      [&](const auto& pk) {
        return GetVec(pk, out_, "actual_qd")[0] == 0.0 && GetVec(pk, out_, "actual_q")[0] > 0.0;
      },
      &p));
  // ramp (0.02 s): 0.002 rad, cruise to t = 0.05 s: 0.006 rad, stop at 10 rad/s^2: 0.002 rad.
  EXPECT_NEAR(GetVec(p, out_, "actual_q")[0], 0.010, 1e-12);
  ASSERT_TRUE(ReceiveUntil(&rtde_, 1.0, [&](const auto& pk) {
    return std::get<std::uint32_t>(pk.values[out_.IndexOf("runtime_state")]) ==
           static_cast<std::uint32_t>(ur_io::rtde::RuntimeState::kStopped);
  }));
}

TEST_F(UrSimStreaming, SpeedLimitViolationCausesAProtectiveStopReportedThroughSafetyMode) {
  UrSim::Options o;
  o.unlock_delay_s = 0.2;
  ASSERT_NO_FATAL_FAILURE(StartStreaming(o));
  ASSERT_NO_FATAL_FAILURE(ConnectScript());
  ASSERT_TRUE(script_.Send("speedj([2.2,0,0,0,0,0],40,1)\n"));  // base limit 2.094 rad/s
  ur_io::rtde::DataPackage p;
  ASSERT_TRUE(ReceiveUntil(
      &rtde_, 2.0,
      [&](const auto& pk) {
        return GetInt(pk, out_, "safety_mode") ==
               static_cast<int>(ur_io::rtde::SafetyMode::kProtectiveStop);
      },
      &p));
  std::uint32_t bits = std::get<std::uint32_t>(p.values[out_.IndexOf("safety_status_bits")]);
  EXPECT_TRUE(bits & (1u << ur_io::rtde::kSafetyBitProtectiveStopped));
  EXPECT_FALSE(bits & (1u << ur_io::rtde::kSafetyBitNormal));
  EXPECT_EQ(GetVec(p, out_, "actual_q")[0], 0.0);  // the command never moved the arm
  bool told = false;
  for (const auto& m : rtde_.text_messages())
    told |= m.message.find("Protective stop") != std::string::npos;
  EXPECT_TRUE(told);
  // Motion is refused while stopped; stopj is still taken.
  ASSERT_TRUE(script_.Send("speedj([0.1,0,0,0,0,0],1,1)\nstopj(2)\n"));
  ASSERT_TRUE(WaitForLog(*sim_, 3));
  auto log = sim_->script_log();
  EXPECT_FALSE(log[1].accepted);
  EXPECT_NE(log[1].error.find("PROTECTIVE_STOP"), std::string::npos) << log[1].error;
  EXPECT_TRUE(log[2].accepted);
  // Dashboard: the 5 s rule (here 0.2 s), then release.
  ur_io::dashboard::DashboardClient d;
  std::string reply;
  ASSERT_TRUE(d.Connect("127.0.0.1", sim_->dashboard_port(), 1.0, &why_)) << why_;
  ASSERT_TRUE(d.Send("safetymode", 1.0, &reply, &why_));
  EXPECT_EQ(reply, "Safetymode: PROTECTIVE_STOP");
  ASSERT_TRUE(d.Send("unlock protective stop", 1.0, &reply, &why_));
  EXPECT_NE(reply.find("Cannot unlock protective stop until 5s"), std::string::npos) << reply;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_TRUE(d.Send("unlock protective stop", 1.0, &reply, &why_));
  EXPECT_EQ(reply, "Protective stop releasing");
  ASSERT_TRUE(ReceiveUntil(&rtde_, 1.0, [&](const auto& pk) {
    return GetInt(pk, out_, "safety_mode") == static_cast<int>(ur_io::rtde::SafetyMode::kNormal);
  }));
}

TEST_F(UrSimStreaming, PositionLimitCausesAProtectiveStopAtTheLimit) {
  UrSim::Options o;
  o.q0 = {0, 0, 0, 0, 0, 6.27};
  ASSERT_NO_FATAL_FAILURE(StartStreaming(o));
  ASSERT_NO_FATAL_FAILURE(ConnectScript());
  ASSERT_TRUE(script_.Send("speedj([0,0,0,0,0,1.0],40,2)\n"));
  ur_io::rtde::DataPackage p;
  ASSERT_TRUE(ReceiveUntil(
      &rtde_, 2.0,
      [&](const auto& pk) {
        return GetInt(pk, out_, "safety_mode") ==
               static_cast<int>(ur_io::rtde::SafetyMode::kProtectiveStop);
      },
      &p));
  EXPECT_LE(GetVec(p, out_, "actual_q")[5], 2.0 * M_PI);
  EXPECT_GT(GetVec(p, out_, "actual_q")[5], 6.27);
}

TEST_F(UrSimStreaming, UnsupportedScriptIsAnsweredWithAnErrorTextMessageAndNoMotion) {
  ASSERT_NO_FATAL_FAILURE(StartStreaming());
  ASSERT_NO_FATAL_FAILURE(ConnectScript());
  ASSERT_TRUE(script_.Send("movej([1,1,1,1,1,1])\nspeedj([0.1,0,0,0,0,0],1)   junk\n"));
  ASSERT_TRUE(WaitForLog(*sim_, 2));
  for (const auto& e : sim_->script_log()) EXPECT_FALSE(e.accepted) << e.line;
  int errors = 0;
  ASSERT_TRUE(ReceiveUntil(&rtde_, 1.0, [&](const auto&) {
    errors = 0;
    for (const auto& m : rtde_.text_messages())
      errors += m.level == ur_io::rtde::MessageLevel::kError;
    return errors >= 2;
  }));
  EXPECT_NE(rtde_.text_messages().front().message.find("unsupported command 'movej'"),
            std::string::npos);
  EXPECT_EQ(rtde_.text_messages().front().source, "URScript");
  ur_io::rtde::DataPackage p;
  ASSERT_TRUE(ReceiveUntil(
      &rtde_, 1.0, [](const auto&) { return true; }, &p));
  for (double q : GetVec(p, out_, "actual_q")) EXPECT_EQ(q, 0.0);
}

TEST(UrSim, DashboardAnswersTheCommonCommandsAndGatesMotionOnRobotMode) {
  auto sim = StartSim();
  ur_io::dashboard::DashboardClient d;
  std::string reply, why;
  ASSERT_TRUE(d.Connect("127.0.0.1", sim->dashboard_port(), 1.0, &why)) << why;
  auto ask = [&](const char* cmd) {
    EXPECT_TRUE(d.Send(cmd, 1.0, &reply, &why)) << why;
    return reply;
  };
  EXPECT_EQ(ask("robotmode"), "Robotmode: RUNNING");
  EXPECT_EQ(ask("safetystatus"), "Safetystatus: NORMAL");
  EXPECT_EQ(ask("is in remote control"), "true");
  EXPECT_EQ(ask("running"), "Program running: false");
  EXPECT_EQ(ask("programState"), "STOPPED <unnamed>");
  EXPECT_EQ(ask("PolyscopeVersion").rfind("URSoftware 3.15", 0), 0u) << reply;
  EXPECT_EQ(ask("get robot model"), "UR10");
  EXPECT_EQ(ask("play").rfind("Failed to execute: play", 0), 0u);
  EXPECT_EQ(ask("load /x.urp"), "File not found: /x.urp");
  EXPECT_EQ(ask("fly away"), "Could not understand: 'fly away'");
  EXPECT_EQ(ask("power off"), "Powering off");
  EXPECT_EQ(ask("robotmode"), "Robotmode: POWER_OFF");
  ScriptConnection s;
  ASSERT_TRUE(s.Connect(sim->script_port(), &why));
  ASSERT_TRUE(s.Send("speedj([0.1,0,0,0,0,0],1,1)\n"));
  ASSERT_TRUE(WaitForLog(*sim, 1));
  EXPECT_FALSE(sim->script_log()[0].accepted);
  EXPECT_NE(sim->script_log()[0].error.find("POWER_OFF"), std::string::npos);
  EXPECT_EQ(ask("power on"), "Powering on");
  EXPECT_EQ(ask("robotmode"), "Robotmode: IDLE");
  EXPECT_EQ(ask("brake release"), "Brake releasing");
  EXPECT_EQ(ask("robotmode"), "Robotmode: RUNNING");
  ASSERT_TRUE(s.Send("speedj([0.1,0,0,0,0,0],1,1)\n"));
  ASSERT_TRUE(WaitForLog(*sim, 2));
  EXPECT_TRUE(sim->script_log()[1].accepted) << sim->script_log()[1].error;
  EXPECT_EQ(ask("running"), "Program running: true");
  EXPECT_EQ(ask("stop"), "Stopped");
  EXPECT_EQ(ask("quit"), "Disconnected");
}

TEST_F(UrSimStreaming, SpeedSliderInputScalesMotion) {
  ASSERT_NO_FATAL_FAILURE(StartStreaming());
  ur_io::rtde::Recipe in;
  ASSERT_TRUE(rtde_.SetupInputs({"speed_slider_mask", "speed_slider_fraction"}, &in, &why_))
      << why_;
  std::vector<ur_io::rtde::Value> v = {std::uint32_t{1}, 0.5};
  ASSERT_TRUE(rtde_.SendInputs(in, v, &why_));
  ASSERT_NO_FATAL_FAILURE(ConnectScript());
  ASSERT_TRUE(ReceiveUntil(&rtde_, 1.0,
                           [&](const auto& pk) { return Get(pk, out_, "speed_scaling") == 0.5; }));
  ASSERT_TRUE(script_.Send("speedj([0.2,0,0,0,0,0],40,5)\n"));
  ASSERT_TRUE(ReceiveUntil(&rtde_, 1.0, [&](const auto& pk) {
    return std::abs(GetVec(pk, out_, "actual_qd")[0] - 0.1) < 1e-12;
  }));
}

TEST(UrSim, ServojReachesItsTargetAndSpeedlMovesTheToolAlongItsTwist) {
  UrSim::Options o;
  o.q0 = {0, -1.2, 1.3, -1.6, -1.57, 0.3};  // away from singularities
  auto sim = StartSim(o);
  RtdeClient c;
  ur_io::rtde::Recipe out;
  std::string why;
  ASSERT_TRUE(c.Connect("127.0.0.1", sim->rtde_port(), &why) && c.NegotiateProtocol(&why));
  ASSERT_TRUE(c.SetupOutputs({"timestamp", "actual_q", "actual_TCP_pose", "runtime_state"}, 125.0,
                             &out, &why))
      << why;
  ASSERT_TRUE(c.Start(&why));
  ScriptConnection s;
  ASSERT_TRUE(s.Connect(sim->script_port(), &why));
  ASSERT_TRUE(s.Send("servoj([0.05,-1.2,1.3,-1.6,-1.57,0.3],0,0,0.2,0.1,300)\n"));
  ur_io::rtde::DataPackage p;
  ASSERT_TRUE(ReceiveUntil(
      &c, 2.0,
      [&](const auto& pk) { return std::abs(GetVec(pk, out, "actual_q")[0] - 0.05) < 1e-12; }, &p));
  ur_io::rtde::DataPackage a, b;
  ASSERT_TRUE(ReceiveUntil(
      &c, 1.0, [](const auto&) { return true; }, &a));
  ASSERT_TRUE(s.Send("speedl([0.05,0,0,0,0,0],10,0.5)\n"));
  ASSERT_TRUE(WaitForLog(*sim, 2));
  ASSERT_TRUE(sim->script_log()[1].accepted) << sim->script_log()[1].error;
  ASSERT_TRUE(ReceiveUntil(
      &c, 2.0,
      [&](const auto& pk) {
        return std::get<std::uint32_t>(pk.values[out.IndexOf("runtime_state")]) ==
                   static_cast<std::uint32_t>(ur_io::rtde::RuntimeState::kStopped) &&
               Get(pk, out, "timestamp") > Get(a, out, "timestamp") + 0.6;
      },
      &b));
  std::array<double, 6> pa = GetVec(a, out, "actual_TCP_pose"),
                        pb = GetVec(b, out, "actual_TCP_pose");
  // 0.05 m/s for 0.5 s (plus ramps of 5 ms): about 25 mm along x, nothing along y and z. The
  // joint step follows the twist with a first-order (per tick) error, hence the 1 mm bound.
  EXPECT_NEAR(pb[0] - pa[0], 0.025, 1e-3);
  EXPECT_NEAR(pb[1] - pa[1], 0.0, 1e-3);
  EXPECT_NEAR(pb[2] - pa[2], 0.0, 1e-3);
}

// ---- faults ----

TEST_F(UrSimFaults, DisconnectDropsEveryConnection) {
  ASSERT_NO_FATAL_FAILURE(StartStreamingWithFaults("disconnect@0.2s"));
  ASSERT_NO_FATAL_FAILURE(ConnectScript());
  RtdeClient::Receive st = RtdeClient::Receive::kData;
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (st == RtdeClient::Receive::kData && std::chrono::steady_clock::now() < deadline) {
    ur_io::rtde::DataPackage p;
    int skipped = 0;
    st = rtde_.ReceiveLatest(1.0, &p, &skipped, &why_);
  }
  EXPECT_EQ(st, RtdeClient::Receive::kClosed);
  std::array<std::uint8_t, 8> buf;
  std::size_t got = 0;
  EXPECT_EQ(ur_io::net::RecvSome(script_.socket(), buf, 1.0, &got, &why_),
            ur_io::net::IoStatus::kClosed);
  // The listeners stay: a client can come back (e.g. to send a stop).
  ScriptConnection again;
  ASSERT_TRUE(again.Connect(sim_->script_port(), &why_)) << why_;
  ASSERT_TRUE(again.Send("stopj(4)\n"));
  ASSERT_TRUE(WaitForLog(*sim_, 1));
  EXPECT_EQ(sim_->stats().faults_fired, std::vector<std::string>{"disconnect@200ms"});
}

TEST_F(UrSimFaults, StaleDataRepeatsTheLastStateWhileStreaming) {
  ASSERT_NO_FATAL_FAILURE(StartStreamingWithFaults("stale@0.2s:0.3s"));
  double prev = -1.0;
  int repeats = 0;
  ASSERT_TRUE(ReceiveUntil(&rtde_, 3.0, [&](const auto& pk) {
    double t = Get(pk, out_, "timestamp");
    if (t == prev) repeats += 1 + testing::g_coalesced;  // repeated packages, read or coalesced
    prev = t;
    return repeats >= 10;
  }));
  // ... and the stream becomes fresh again after the stale window.
  ASSERT_TRUE(
      ReceiveUntil(&rtde_, 2.0, [&](const auto& pk) { return Get(pk, out_, "timestamp") > prev; }));
}

TEST_F(UrSimFaults, DelayHoldsPackagesAndDeliversTheBacklog) {
  ASSERT_NO_FATAL_FAILURE(StartStreamingWithFaults("delay@0.2s:100ms"));
  double biggest_gap = 0.0;
  int biggest_skip = 0;
  auto last = std::chrono::steady_clock::now();
  int n = 0;
  ASSERT_TRUE(ReceiveUntil(&rtde_, 3.0, [&](const auto&) {
    auto now = std::chrono::steady_clock::now();
    biggest_gap = std::max(biggest_gap, std::chrono::duration<double>(now - last).count());
    last = now;
    n += 1 + testing::g_coalesced;  // packages, not reads
    return n >= 100;
  }));
  (void)biggest_skip;
  EXPECT_GT(biggest_gap, 0.05);  // the 100 ms hold shows as one long gap
}

TEST_F(UrSimFaults, LoseDropsTheGivenNumberOfPackages) {
  ASSERT_NO_FATAL_FAILURE(StartStreamingWithFaults("lose@0.2s:3"));
  ASSERT_TRUE(
      ReceiveUntil(&rtde_, 3.0, [&](const auto&) { return sim_->stats().packages_lost >= 3; }));
  EXPECT_EQ(sim_->stats().packages_lost, 3u);
}

TEST_F(UrSimFaults, ProtectiveStopIsReported) {
  ASSERT_NO_FATAL_FAILURE(StartStreamingWithFaults("protective-stop@0.1s"));
  ASSERT_TRUE(ReceiveUntil(&rtde_, 2.0, [&](const auto& pk) {
    return GetInt(pk, out_, "safety_mode") ==
           static_cast<int>(ur_io::rtde::SafetyMode::kProtectiveStop);
  }));
  EXPECT_EQ(sim_->stats().protective_stops, 1);
}

// Reduced mode: safety_mode REDUCED and its status bit, the motion goes on (a speedj is
// accepted) with every speed scaled by the fault's 0.25 (speed_scaling; the slider stays 1).
TEST_F(UrSimFaults, ReducedModeScalesEverySpeedAndIsReported) {
  ASSERT_NO_FATAL_FAILURE(StartStreamingWithFaults("reduced@0.1s:0.25"));
  ASSERT_TRUE(ReceiveUntil(&rtde_, 2.0, [&](const auto& pk) {
    return GetInt(pk, out_, "safety_mode") == static_cast<int>(ur_io::rtde::SafetyMode::kReduced);
  }));
  ASSERT_NO_FATAL_FAILURE(ConnectScript());
  ASSERT_TRUE(script_.Send("speedj([0.2,0,0,0,0,0],40,5)\n"));
  ur_io::rtde::DataPackage last;
  ASSERT_TRUE(ReceiveUntil(&rtde_, 1.0, [&](const auto& pk) {
    last = pk;
    return std::abs(GetVec(pk, out_, "actual_qd")[0] - 0.05) < 1e-12;
  }));
  EXPECT_EQ(Get(last, out_, "speed_scaling"), 0.25);
  const auto bits = std::get<std::uint32_t>(last.values[out_.IndexOf("safety_status_bits")]);
  EXPECT_EQ(bits, 1u << ur_io::rtde::kSafetyBitReduced);
  EXPECT_EQ(std::get<std::uint32_t>(last.values[out_.IndexOf("runtime_state")]),
            static_cast<std::uint32_t>(ur_io::rtde::RuntimeState::kPlaying));
}

TEST(UrSim, OptionsAreValidated) {
  UrSim::Options o;
  o.rate_hz = 100;
  EXPECT_THROW(UrSim{o}, std::invalid_argument);
  o = {};
  o.q0[2] = 7.0;
  try {
    UrSim s{o};
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("q0[2]"), std::string::npos) << e.what();
  }
  o = {};
  o.bind_address = "not-an-address";
  UrSim s{o};
  std::string why;
  EXPECT_FALSE(s.Start(&why));
  EXPECT_NE(why.find("bind address"), std::string::npos) << why;
}

}  // namespace
}  // namespace lyapac::ur_sim
