// Soak of ur-sim under load, on the wall clock (its subject is timing): 16 RTDE clients at the
// robot rate with 20-field recipes, a dashboard client polling every 10 ms, a client that
// stalls without reading, one that sends garbage on every port, one beyond the connection
// limit, and `lyapac run-ur` (scenarios/ur5e-500hz.yaml, clik) streaming speedj at 500 Hz.
// Asserted (true on any host): every well-behaved client got every package (counted by
// timestamp), the stalled and garbage clients were dropped, the refused client read the
// refusal, run-ur ended `completed` and received every package. Measured and printed (a
// loaded CI host sets these): run-ur's package-to-command latency p50/p99/p99.9/max, its
// missed/bridged counters, its longest gap between packages, the simulator's late wake-ups.
// Duration: LYAPAC_SOAK_S (default 20 s; scripts/soak.sh runs the full 60 s); run-ur's
// watchdog: LYAPAC_SOAK_WATCHDOG_MS (default 1000, as the loopback tests: the run must complete
// on any host; run-ur's own 50 ms ended a 60 s run after 38.7 s on a loaded 2-core machine).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/robot/cli_test_support.h"
#include "tests/ur_sim/test_support.h"
#include "ur_io/net/socket.h"
#include "ur_io/rtde/client.h"
#include "ur_sim/ur_sim.h"

namespace {

using lyapac::test::fs::path;
using lyapac::ur_sim::UrSim;
using lyapac::ur_sim::testing::SyncedLog;
namespace rtde = lyapac::ur_io::rtde;
namespace net = lyapac::ur_io::net;

constexpr double kRateHz = 500.0;
constexpr double kPeriodS = 1.0 / kRateHz;
constexpr int kRtdeClients = 16;

double EnvOr(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atof(v) : fallback;
}

// One RTDE client at the robot rate: counts packages by timestamp until told to stop.
struct StreamCounter {
  std::string error;
  long long received = 0;
  double first = -1.0, last = -1.0;
  double max_gap_s = 0.0;
  long long Missing() const {
    return first < 0.0 ? -1 : std::llround((last - first) / kPeriodS) + 1 - received;
  }
  void Run(std::uint16_t port, const std::atomic<bool>* stop) {
    rtde::RtdeClient c;
    rtde::Recipe r;
    if (!(c.Connect("127.0.0.1", port, &error) && c.NegotiateProtocol(&error) &&
          c.SetupOutputs(lyapac::ur_sim::testing::TwentyFields(), kRateHz, &r, &error) &&
          c.Start(&error))) {
      return;
    }
    const std::size_t ts = r.IndexOf("timestamp");
    rtde::DataPackage p;
    while (!stop->load()) {
      int skipped = 0;
      rtde::RtdeClient::Receive st = c.ReceiveLatest(0.5, &p, &skipped, &error);
      if (st == rtde::RtdeClient::Receive::kTimeout) continue;
      if (st != rtde::RtdeClient::Receive::kData) return;
      double t = std::get<double>(p.values[ts]);
      // Packages coalesced into the first one are older than it: not counted.
      received += first < 0.0 ? 1 : 1 + skipped;
      if (first < 0.0) first = t;
      if (last >= 0.0) max_gap_s = std::max(max_gap_s, t - last);
      last = t;
    }
    error.clear();
  }
};

// The dashboard client: "robotmode" every 10 ms, each answered before the next.
struct DashboardPoller {
  std::string error;
  int requests = 0, replies = 0;
  double max_reply_ms = 0.0;
  void Run(std::uint16_t port, const std::atomic<bool>* stop) {
    net::Socket s;
    if (!net::ConnectTcp("127.0.0.1", port, 2.0, &s, &error)) return;
    std::string rx;
    if (!ReadLine(s, &rx)) return;  // banner
    auto next = std::chrono::steady_clock::now();
    while (!stop->load()) {
      next += std::chrono::milliseconds(10);
      std::this_thread::sleep_until(next);
      auto t0 = std::chrono::steady_clock::now();
      if (net::SendAll(s, "robotmode\n", 2.0, &error) != net::IoStatus::kOk) return;
      ++requests;
      if (!ReadLine(s, &rx)) return;
      if (rx.rfind("Robotmode: ", 0) != 0) {
        error = "unexpected reply '" + rx + "'";
        return;
      }
      ++replies;
      std::chrono::duration<double, std::milli> dt = std::chrono::steady_clock::now() - t0;
      max_reply_ms = std::max(max_reply_ms, dt.count());
      if (next < std::chrono::steady_clock::now() - std::chrono::seconds(1)) {
        next = std::chrono::steady_clock::now();  // a stalled test process: no burst
      }
    }
    error.clear();
  }
  // One reply line (without the newline) within 20 s.
  bool ReadLine(const net::Socket& s, std::string* line) {
    std::vector<std::uint8_t> buf(1);
    line->clear();
    for (int i = 0; i < 40;) {
      std::size_t n = 0;
      net::IoStatus st = net::RecvSome(s, buf, 0.5, &n, &error);
      if (st == net::IoStatus::kTimeout) {
        ++i;
        continue;
      }
      if (st != net::IoStatus::kOk) return false;
      if (buf[0] == '\n') return true;
      line->push_back(static_cast<char>(buf[0]));
    }
    error = "no dashboard reply within 20 s";
    return false;
  }
};

// Garbage on each port: an HTTP request on RTDE, binary bytes on the line ports and the
// primary port. Kept open: the simulator must end what it drops by itself.
std::vector<net::Socket> SendGarbage(const UrSim& sim) {
  std::vector<net::Socket> socks;
  const std::string binary("\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03\n", 12);
  for (auto [port, bytes] :
       {std::pair<std::uint16_t, std::string>{sim.rtde_port(), "GET / HTTP/1.1\r\n\r\n"},
        {sim.dashboard_port(), binary},
        {sim.script_port(), binary},
        {sim.primary_port(), binary}}) {
    net::Socket s;
    std::string why;
    EXPECT_TRUE(net::ConnectTcp("127.0.0.1", port, 2.0, &s, &why)) << why;
    EXPECT_EQ(net::SendAll(s, bytes, 2.0, &why), net::IoStatus::kOk) << why;
    socks.push_back(std::move(s));
  }
  return socks;
}

// Opens RTDE connections until one is refused; returns the refusal text ("" if none) and
// closes the rest. *held: how many were accepted on the way.
std::string ProbeTheLimit(const UrSim& sim, int* held) {
  std::vector<std::unique_ptr<rtde::RtdeClient>> holders;
  std::string refusal;
  for (int i = 0; i <= sim.options().max_clients_per_port && refusal.empty(); ++i) {
    auto c = std::make_unique<rtde::RtdeClient>();
    std::string why;
    if (!c->Connect("127.0.0.1", sim.rtde_port(), &why)) break;
    if (c->NegotiateProtocol(&why)) {
      holders.push_back(std::move(c));
    } else if (!c->text_messages().empty()) {
      refusal = c->text_messages().front().message;
    }
  }
  *held = static_cast<int>(holders.size());
  return refusal;
}

// "latency_ms" of steps.csv, in order.
std::vector<double> CsvColumn(const std::string& csv, const std::string& name) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::size_t col = 0;
  {
    std::istringstream h(line);
    std::string cell;
    for (std::size_t i = 0; std::getline(h, cell, ','); ++i) {
      if (cell == name) col = i;
    }
  }
  std::vector<double> out;
  while (std::getline(in, line)) {
    std::istringstream l(line);
    std::string cell;
    for (std::size_t i = 0; std::getline(l, cell, ','); ++i) {
      if (i == col) out.push_back(std::atof(cell.c_str()));
    }
  }
  return out;
}

double NearestRank(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  std::size_t k = static_cast<std::size_t>(std::ceil(p / 100.0 * v.size()));
  return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
}

// The simulator's event lines ("event ..."): faults, protective stops, warnings.
std::string EventLines(const std::string& log) {
  std::istringstream in(log);
  std::string line, out;
  for (int n = 0; std::getline(in, line) && n < 20;) {
    if (line.find(" event ") == std::string::npos) continue;
    out += line + "\n";
    ++n;
  }
  return out;
}

std::string LoadAverage() { return lyapac::test::ReadFile("/proc/loadavg"); }

TEST(UrSimSoakTiming, SixteenClientsStallGarbageRefusalAndRunUrAt500Hz) {
  const double duration_s = EnvOr("LYAPAC_SOAK_S", 20.0);
  const double watchdog_ms = EnvOr("LYAPAC_SOAK_WATCHDOG_MS", 1000.0);
  ASSERT_GT(duration_s, 1.0);
  path dir = lyapac::test::TempDir("soak");
  SyncedLog log;
  UrSim::Options o;
  o.rate_hz = kRateHz;
  // The e-Series scenario at 500 Hz (scenarios/ur5e-500hz.yaml): its circle stays inside the
  // joint limits for any duration (the paper's UR10 ellipse winds the base joint past its
  // limit after about 28 s: a protective stop, not a timing result).
  o.model = lyapac::ur::ModelType::kUr5e;
  o.q0 = {0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, -1.5707963267948966, 0};
  o.log = log.stream();
  o.max_runtime_s = duration_s + 120.0;
  auto sim = lyapac::ur_sim::testing::StartSim(o);
  ASSERT_TRUE(sim->running());

  std::atomic<bool> stop{false};
  std::vector<StreamCounter> counters(kRtdeClients);
  std::vector<std::thread> threads;
  for (StreamCounter& c : counters) {
    threads.emplace_back(
        [counter = &c, port = sim->rtde_port(), &stop] { counter->Run(port, &stop); });
  }
  DashboardPoller dash;
  threads.emplace_back([&] { dash.Run(sim->dashboard_port(), &stop); });
  // The stalled client: a started 20-field stream, never read.
  rtde::RtdeClient stalled;
  rtde::Recipe rs;
  std::string why;
  ASSERT_TRUE(stalled.Connect("127.0.0.1", sim->rtde_port(), &why) &&
              stalled.NegotiateProtocol(&why) &&
              stalled.SetupOutputs(lyapac::ur_sim::testing::TwentyFields(), kRateHz, &rs, &why) &&
              stalled.Start(&why))
      << why;
  std::vector<net::Socket> garbage = SendGarbage(*sim);

  // --monitor off: the runtime monitor's verdict on a stall-bridged step (a ΔV >= 0, once at
  // step 69 on a loaded host) is not this test's subject; the loop tests cover it.
  // --speedj-time-periods 100 (200 ms, the loop's largest): the simulator serves 16 clients and
  // the garbage in this process, and under TSan it applied a speedj more than speedj's default
  // t (4 periods, 8 ms) after run-ur sent it, so the last one ran out, the arm stopped and
  // run-ur ended program_stopped with a speedj sent on every one of 4101 periods; under ASan,
  // with the rest of the suite on both cores, its event loop caught up 58 ticks (116 ms of robot
  // time) before reading the script lines that had arrived meanwhile, past t = 25 periods
  // (50 ms). Stop detection is the loop tests' subject (lockstep); here t only has to outlast
  // the simulator's own delays.
  const std::string args =
      "run-ur " + std::string(LYAPAC_SOURCE_DIR) + "/scenarios/ur5e-500hz.yaml" +
      " --robot 127.0.0.1 --rtde-port " + std::to_string(sim->rtde_port()) + " --script-port " +
      std::to_string(sim->script_port()) +
      " --rate 500 --set controller=clik --no-preflight --monitor off --speedj-time-periods 100"
      " --duration-s " +
      std::to_string(duration_s) + " --watchdog-ms " + std::to_string(watchdog_ms) + " --out " +
      (dir / "run").string();
  int rc = -1;
  std::thread run_ur([&] { rc = lyapac::test::RunCli(args, dir / "run-ur.out"); });
  // Mid-run (run-ur streaming), probe the connection limit.
  EXPECT_TRUE(log.WaitFor(" ok speedj(", 30.0));
  std::this_thread::sleep_for(std::chrono::duration<double>(std::min(2.0, duration_s / 4)));
  int held = 0;
  const double probe_s = sim->state().timestamp_s;
  const std::string refusal = ProbeTheLimit(*sim, &held);
  const std::string load_mid = LoadAverage();
  run_ur.join();
  stop = true;
  for (auto& t : threads) t.join();
  lyapac::ur_sim::SimStats st = sim->stats();
  sim->Stop();
  const std::string text = log.text();
  {
    std::ofstream(dir / "sim.log") << text;  // kept when the test fails
  }

  // run-ur: completed, and every package it was sent arrived (cycles + coalesced = periods).
  const std::string out = lyapac::test::ReadFile(dir / "run-ur.out");
  ASSERT_EQ(rc, 0) << out << "ur-sim events:\n"
                   << EventLines(text) << "(ur-sim's log: " << (dir / "sim.log").string() << ")";
  nlohmann::json j = nlohmann::json::parse(lyapac::test::ReadFile(dir / "run" / "summary.json"));
  EXPECT_EQ(j["end_reason"], "completed") << out;
  const std::string csv = lyapac::test::ReadFile(dir / "run" / "steps.csv");
  std::vector<double> t = CsvColumn(csv, "robot_time_s");
  std::vector<double> lat = CsvColumn(csv, "latency_ms");
  ASSERT_GT(t.size(), 100u);
  // The packages stamped t.front() .. t.back(): one per row, plus those each later row
  // coalesced. The first row's coalesced packages are stamped before t.front(), so they are not
  // among them (counted with the summary's total, which includes them, a stress run under two
  // CPU hogs found one package more than the span holds).
  const std::vector<double> skipped = CsvColumn(csv, "skipped_packages");
  ASSERT_EQ(skipped.size(), t.size());
  long long periods = std::llround((t.back() - t.front()) / kPeriodS) + 1;
  long long got = static_cast<long long>(t.size()) +
                  std::llround(std::accumulate(skipped.begin() + 1, skipped.end(), 0.0));
  EXPECT_EQ(periods - got, 0) << "run-ur lost packages";
  EXPECT_EQ(st.packages_lost, 0u);

  // Every well-behaved RTDE client got every package over the whole run.
  for (std::size_t i = 0; i < counters.size(); ++i) {
    SCOPED_TRACE("rtde client " + std::to_string(i));
    EXPECT_EQ(counters[i].error, "");
    EXPECT_EQ(counters[i].Missing(), 0);
    EXPECT_GT(counters[i].last - counters[i].first, duration_s);
  }
  EXPECT_EQ(dash.error, "");
  EXPECT_EQ(dash.replies, dash.requests);
  EXPECT_GT(dash.replies, static_cast<int>(duration_s * 50));  // 100/s asked, half on a stall

  // The stalled and garbage clients were dropped, each with its log line.
  EXPECT_NE(text.find("closed: stalled: port " + std::to_string(sim->rtde_port())),
            std::string::npos);
  EXPECT_NE(text.find("closed: malformed stream (garbage dropped)"), std::string::npos);
  for (std::uint16_t port : {sim->dashboard_port(), sim->script_port()}) {
    EXPECT_NE(text.find("closed: garbage dropped: binary byte 0x16 at offset 0 of a line on port " +
                        std::to_string(port)),
              std::string::npos)
        << port;
  }
  // The primary port takes URScript (not run by ur-sim): logged and ignored, not dropped.
  EXPECT_NE(text.find("] ignored 12 bytes (URScript on the primary port"), std::string::npos);
  EXPECT_EQ(refusal, "connection refused: " + std::to_string(o.max_clients_per_port) +
                         " RTDE clients already connected (ur-sim max_clients_per_port)");

  const std::vector<double> periods_ms = CsvColumn(csv, "period_ms");
  const std::size_t longest = static_cast<std::size_t>(
      std::max_element(periods_ms.begin(), periods_ms.end()) - periods_ms.begin());
  long long min_rx = counters.front().received, max_gap_ms = 0;
  for (auto& c : counters) {
    min_rx = std::min(min_rx, c.received);
    max_gap_ms = std::max<long long>(max_gap_ms, std::llround(c.max_gap_s * 1000));
  }
  std::printf(
      "SOAK duration %.0f s at %.0f Hz, watchdog %.0f ms\n"
      "SOAK run-ur: end %s, cycles %zu, packages lost %lld, coalesced %lld, missed periods %d, "
      "bridged cycles %d, late cycles %d, longest package gap %.3f ms (at robot time %.3f s; "
      "limit probe at %.3f s)\n"
      "SOAK run-ur latency package->command [ms]: p50 %.3f  p99 %.3f  p99.9 %.3f  max %.3f\n"
      "SOAK rtde clients: %d x 20 fields, fewest packages %lld, lost 0 each, largest "
      "timestamp gap %lld ms; limit probe: %d more accepted, then refused\n"
      "SOAK dashboard: %d requests, %d replies, slowest %.2f ms\n"
      "SOAK ur-sim: ticks %llu, packages sent %llu, lost %llu, late wake-ups %llu, "
      "overrun ticks %llu\n"
      "SOAK load average mid-run: %s",
      duration_s, kRateHz, watchdog_ms, j["end_reason"].get<std::string>().c_str(), t.size(),
      periods - got, j["skipped_packages"].get<long long>(), j["missed_periods"].get<int>(),
      j["bridged_cycles"].get<int>(), j["late_cycles"].get<int>(), periods_ms[longest],
      t[longest] - t.front(), probe_s - t.front(), NearestRank(lat, 50), NearestRank(lat, 99),
      NearestRank(lat, 99.9), NearestRank(lat, 100), kRtdeClients, min_rx, max_gap_ms, held,
      dash.requests, dash.replies, dash.max_reply_ms, static_cast<unsigned long long>(st.ticks),
      static_cast<unsigned long long>(st.packages_sent),
      static_cast<unsigned long long>(st.packages_lost),
      static_cast<unsigned long long>(st.late_wakeups),
      static_cast<unsigned long long>(st.overrun_ticks), load_mid.c_str());
  lyapac::test::fs::remove_all(dir);
}

}  // namespace
