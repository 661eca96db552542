#include "ur_io/dashboard/dashboard.h"

#include <gtest/gtest.h>

namespace lyapac::ur_io::dashboard {
namespace {

TEST(Dashboard, ParsesTheCommonCommands) {
  for (Request r : {Request::kPowerOn,
                    Request::kPowerOff,
                    Request::kBrakeRelease,
                    Request::kUnlockProtectiveStop,
                    Request::kCloseSafetyPopup,
                    Request::kRestartSafety,
                    Request::kPlay,
                    Request::kStop,
                    Request::kPause,
                    Request::kRobotMode,
                    Request::kSafetyMode,
                    Request::kSafetyStatus,
                    Request::kProgramState,
                    Request::kRunning,
                    Request::kPolyscopeVersion,
                    Request::kGetRobotModel,
                    Request::kGetSerialNumber,
                    Request::kIsInRemoteControl,
                    Request::kQuit,
                    Request::kShutdown}) {
    std::optional<ParsedRequest> p = ParseRequest(std::string(ToString(r)) + "\n");
    ASSERT_TRUE(p.has_value()) << ToString(r);
    EXPECT_EQ(p->request, r);
  }
  std::optional<ParsedRequest> load = ParseRequest("load /programs/x.urp\r\n");
  ASSERT_TRUE(load.has_value());
  EXPECT_EQ(load->request, Request::kLoad);
  EXPECT_EQ(load->argument, "/programs/x.urp");
  EXPECT_EQ(ParseRequest("programstate")->request, Request::kProgramState);
  EXPECT_FALSE(ParseRequest("load").has_value());
  EXPECT_FALSE(ParseRequest("power on now").has_value());
  EXPECT_FALSE(ParseRequest("").has_value());
}

TEST(Dashboard, ClientRefusesMultiLineCommandsBeforeSending) {
  DashboardClient c;
  std::string reply, why;
  EXPECT_FALSE(c.Send("stop\nplay", 0.1, &reply, &why));
  EXPECT_NE(why.find("one line"), std::string::npos) << why;
  EXPECT_FALSE(c.Send("", 0.1, &reply, &why));
}

}  // namespace
}  // namespace lyapac::ur_io::dashboard
