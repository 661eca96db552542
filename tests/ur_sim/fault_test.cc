#include "ur_sim/fault.h"

#include <gtest/gtest.h>

namespace lyapac::ur_sim {
namespace {

TEST(SimFault, ParsesTheDocumentedSpecs) {
  auto f = ParseFaults(
      "disconnect@2s,stale@1s,delay@1s:20ms,protective-stop@3s,lose@0.5:4,stale@1s:250ms");
  ASSERT_EQ(f.size(), 6u);
  EXPECT_EQ(f[0].kind, FaultKind::kDisconnect);
  EXPECT_DOUBLE_EQ(f[0].at_s, 2.0);
  EXPECT_EQ(f[1].kind, FaultKind::kStale);
  EXPECT_DOUBLE_EQ(f[1].duration_s, 0.0);
  EXPECT_EQ(f[2].kind, FaultKind::kDelay);
  EXPECT_DOUBLE_EQ(f[2].duration_s, 0.020);
  EXPECT_EQ(f[3].kind, FaultKind::kProtectiveStop);
  EXPECT_EQ(f[4].count, 4);
  EXPECT_DOUBLE_EQ(f[4].at_s, 0.5);
  EXPECT_DOUBLE_EQ(f[5].duration_s, 0.25);
  EXPECT_EQ(ToString(f[2]), "delay@1s:20ms");
  EXPECT_EQ(ToString(f[4]), "lose@500ms:4");
  EXPECT_TRUE(ParseFaults("").empty());
  auto g = ParseFaults("program-stop@2s,slider@1s:0.5");
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g[0].kind, FaultKind::kProgramStop);
  EXPECT_DOUBLE_EQ(g[0].at_s, 2.0);
  EXPECT_EQ(g[1].kind, FaultKind::kSlider);
  EXPECT_DOUBLE_EQ(g[1].fraction, 0.5);
  EXPECT_EQ(ToString(g[1]), "slider@1s:0.5");
  auto r = ParseFaults("reduced@1s,reduced@2s:0.25");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].kind, FaultKind::kReduced);
  EXPECT_DOUBLE_EQ(r[0].fraction, 0.5);  // the default scaling
  EXPECT_DOUBLE_EQ(r[1].fraction, 0.25);
  EXPECT_EQ(ToString(r[1]), "reduced@2s:0.25");
}

TEST(SimFault, RejectsBadSpecsNamingTheItem) {
  for (const char* bad :
       {"explode@1s",        "disconnect",   "disconnect@",    "disconnect@-1s",
        "disconnect@1s:2",   "delay@1s",     "delay@1s:0ms",   "lose@1s",
        "lose@1s:0",         "lose@1s:x",    "stale@1h",       "disconnect@1s,,stale@2s",
        "program-stop@1s:2", "slider@1s",    "slider@1s:1.5",  "slider@1s:-0.1",
        "slider@1s:x",       "reduced@1s:0", "reduced@1s:1.5", "reduced@1s:x"}) {
    try {
      ParseFaults(bad);
      ADD_FAILURE() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--fault"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace lyapac::ur_sim
