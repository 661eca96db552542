// Tests against a real UR arm. Built only with -DLYAPAC_HARDWARE_TESTS=ON; the robot address
// is an argument: ur_hardware_test --robot=192.168.1.10 (or LYAPAC_ROBOT_HOST at configure
// time for ctest). They read state, query the dashboard and send zero-speed commands; the one
// test that moves the arm (wrist 3 by about 0.025 rad) also needs --allow-motion.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include "controller/registry.h"
#include "robot/control_loop.h"
#include "scenarios/scenario.h"
#include "ur_io/dashboard/dashboard.h"
#include "ur_io/net/socket.h"
#include "ur_io/rtde/client.h"
#include "ur_io/rtde/fields.h"
#include "ur_io/script/script.h"

namespace {

std::string g_robot;
bool g_allow_motion = false;

using namespace lyapac::ur;

struct Connection {
  ur_io::rtde::RtdeClient client;
  ur_io::rtde::Recipe recipe;
  double rate_hz = 125.0;
};

void Connect(Connection* c) {
  std::string why;
  ASSERT_TRUE(c->client.Connect(g_robot, 30004, &why)) << why;
  ASSERT_TRUE(c->client.NegotiateProtocol(&why)) << why;
  ur_io::rtde::ControllerVersion v;
  ASSERT_TRUE(c->client.GetControllerVersion(&v, &why)) << why;
  c->rate_hz = v.major >= 5 ? 500.0 : 125.0;
  ASSERT_TRUE(c->client.SetupOutputs({"timestamp", "actual_q", "robot_mode", "safety_mode"},
                                     c->rate_hz, &c->recipe, &why))
      << why;
  ASSERT_TRUE(c->client.Start(&why)) << why;
}

std::array<double, 6> ReadQ(Connection* c) {
  ur_io::rtde::DataPackage p;
  int skipped = 0;
  std::string why;
  EXPECT_EQ(c->client.ReceiveLatest(1.0, &p, &skipped, &why),
            ur_io::rtde::RtdeClient::Receive::kData)
      << why;
  return std::get<std::array<double, 6>>(p.values[c->recipe.IndexOf("actual_q")]);
}

TEST(UrHardware, StreamsStateAtTheControllerRate) {
  Connection c;
  Connect(&c);
  std::string why;
  double first = -1, last = -1;
  int n = 0;
  auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(1)) {
    ur_io::rtde::DataPackage p;
    int skipped = 0;
    ASSERT_EQ(c.client.ReceiveLatest(1.0, &p, &skipped, &why),
              ur_io::rtde::RtdeClient::Receive::kData)
        << why;
    double t = std::get<double>(p.values[c.recipe.IndexOf("timestamp")]);
    if (first < 0) first = t;
    EXPECT_GT(t, last);
    last = t;
    n += 1 + skipped;
  }
  EXPECT_NEAR(n / (last - first), c.rate_hz, 0.1 * c.rate_hz);
}

TEST(UrHardware, DashboardAnswers) {
  ur_io::dashboard::DashboardClient d;
  std::string why, reply;
  ASSERT_TRUE(d.Connect(g_robot, 29999, 2.0, &why)) << why;
  ASSERT_TRUE(d.Send("robotmode", 2.0, &reply, &why)) << why;
  EXPECT_EQ(reply.rfind("Robotmode: ", 0), 0u) << reply;
  ASSERT_TRUE(d.Send("PolyscopeVersion", 2.0, &reply, &why)) << why;
  EXPECT_NE(reply.find("URSoftware"), std::string::npos) << reply;
}

TEST(UrHardware, ZeroSpeedCommandsDoNotMoveTheArm) {
  Connection c;
  Connect(&c);
  ur_io::net::Socket script;
  std::string why;
  ASSERT_TRUE(ur_io::net::ConnectTcp(g_robot, 30002, 2.0, &script, &why)) << why;
  std::array<double, 6> q0 = ReadQ(&c);
  ur_io::script::Line l;
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE(ur_io::script::FormatSpeedj({0, 0, 0, 0, 0, 0}, 1.0, 0.1, nullptr, &l, &why));
    ASSERT_EQ(ur_io::net::SendAll(script, l.view(), 1.0, &why), ur_io::net::IoStatus::kOk) << why;
    ReadQ(&c);
  }
  ASSERT_TRUE(ur_io::script::FormatStopj(4.0, &l, &why));
  ASSERT_EQ(ur_io::net::SendAll(script, l.view(), 1.0, &why), ur_io::net::IoStatus::kOk) << why;
  std::array<double, 6> q1 = ReadQ(&c);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(q1[i], q0[i], 1e-4) << i;
}

TEST(UrHardware, DryRunOfTheExperimentComputesEveryCycle) {
  Connection probe;
  Connect(&probe);
  const double rate = probe.rate_hz;
  probe.client.Close();
  auto s = lyapac::scenarios::LoadScenario(
      std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-experiment.yaml",
      {"sample_time_s=" + std::to_string(1.0 / rate), "duration_s=2"});
  auto ctl = lyapac::controller::MakeController(s, s.controller);
  auto ref = lyapac::controller::MakeTrajectory(s.reference);
  loop::LoopOptions lo;
  lo.host = g_robot;
  lo.rate_hz = rate;
  lo.duration_s = 2.0;
  lo.dry_run = true;
  lo.monitor.Q = s.common.Q;
  loop::ControlLoop l(s.model, *ref, ctl.get(), nullptr, lo);
  std::vector<lyapac::controller::StepRecord> steps;
  std::vector<loop::CycleRecord> cycles;
  loop::LoopSummary sum = l.Run(nullptr, &steps, &cycles);
  EXPECT_EQ(sum.end_reason, loop::EndReason::kCompleted) << sum.message;
  EXPECT_GT(steps.size(), static_cast<std::size_t>(1.8 * rate));
  std::printf("%s", sum.BriefReport().c_str());
}

TEST(UrHardware, WristThreeMovesAsCommanded) {
  if (!g_allow_motion) GTEST_SKIP() << "needs --allow-motion";
  Connection c;
  Connect(&c);
  ur_io::net::Socket script;
  std::string why;
  ASSERT_TRUE(ur_io::net::ConnectTcp(g_robot, 30002, 2.0, &script, &why)) << why;
  std::array<double, 6> q0 = ReadQ(&c);
  ur_io::script::Line l;
  ASSERT_TRUE(ur_io::script::FormatSpeedj({0, 0, 0, 0, 0, 0.05}, 0.5, 0.5, nullptr, &l, &why));
  ASSERT_EQ(ur_io::net::SendAll(script, l.view(), 1.0, &why), ur_io::net::IoStatus::kOk) << why;
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  std::array<double, 6> q1 = ReadQ(&c);
  ASSERT_TRUE(ur_io::script::FormatStopj(4.0, &l, &why));
  ur_io::net::SendAll(script, l.view(), 1.0, &why);
  // 0.05 rad/s for 0.5 s with 0.1 s ramps at each end: about 0.025 rad.
  EXPECT_NEAR(q1[5] - q0[5], 0.025, 0.005);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(q1[i], q0[i], 1e-3) << i;
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--robot=", 0) == 0) g_robot = a.substr(8);
    if (a == "--allow-motion") g_allow_motion = true;
  }
  if (g_robot.empty()) {
    std::fprintf(stderr, "ur_hardware_test: expected --robot=HOST (the UR controller address)\n");
    return 2;
  }
  return RUN_ALL_TESTS();
}
