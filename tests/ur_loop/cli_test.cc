// The lyapac CLI end to end: `lyapac ur-sim` as a process, `lyapac run-ur` against it.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;

const std::string kCli = LYAPAC_CLI_PATH;
const std::string kExperiment = std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-experiment.yaml";

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path TempDir(const std::string& name) {
  fs::path d =
      fs::temp_directory_path() / ("lyapac_cli_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A `lyapac ur-sim` child process on free ports; SIGTERM and reaped on destruction.
class SimProcess {
 public:
  SimProcess(const std::vector<std::string>& extra, const fs::path& log) : log_(log) {
    std::vector<std::string> args = {
        kCli, "ur-sim",          "--rtde-port", "0", "--script-port", "0", "--dashboard-port",
        "0",  "--max-runtime-s", "60"};
    args.insert(args.end(), extra.begin(), extra.end());
    pid_ = ::fork();
    if (pid_ == 0) {
      std::FILE* f = std::freopen(log.c_str(), "w", stdout);
      (void)f;
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      std::_Exit(127);
    }
    // Wait (bounded) for the listening line with the ports.
    std::regex re("rtde ([0-9]+), script ([0-9]+), dashboard ([0-9]+)");
    for (int i = 0; i < 500 && rtde_ == 0; ++i) {
      std::smatch m;
      std::string text = ReadFile(log_);
      if (std::regex_search(text, m, re)) {
        rtde_ = std::stoi(m[1]);
        script_ = std::stoi(m[2]);
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
  }
  ~SimProcess() { Stop(); }
  int Stop() {
    if (pid_ <= 0) return status_;
    ::kill(pid_, SIGTERM);
    int st = 0;
    ::waitpid(pid_, &st, 0);
    pid_ = -1;
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return status_;
  }
  int rtde() const { return rtde_; }
  int script() const { return script_; }
  std::string log() const { return ReadFile(log_); }

 private:
  fs::path log_;
  pid_t pid_ = -1;
  int rtde_ = 0, script_ = 0;
  int status_ = -1;
};

int RunCli(const std::string& args, const fs::path& output) {
  std::string cmd = kCli + " " + args + " > " + output.string() + " 2>&1";
  int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(CliRunUr, DrivesTheSimulatorAndWritesTheRunDirectory) {
  fs::path dir = TempDir("ok");
  SimProcess sim({"--q0", "2.0943951023931953,0,0,0,0,0"}, dir / "sim.log");
  ASSERT_GT(sim.rtde(), 0) << sim.log();
  int rc =
      RunCli("run-ur " + kExperiment + " --robot 127.0.0.1 --rtde-port " +
                 std::to_string(sim.rtde()) + " --script-port " + std::to_string(sim.script()) +
                 " --rate 125 --duration-s 2 --watchdog-periods 50 --out " + (dir / "run").string(),
             dir / "run-ur.out");
  EXPECT_EQ(rc, 0) << ReadFile(dir / "run-ur.out");
  nlohmann::json j = nlohmann::json::parse(ReadFile(dir / "run" / "summary.json"));
  EXPECT_EQ(j["end_reason"], "completed");
  EXPECT_EQ(j["sample_time_s"], 0.008);
  EXPECT_EQ(j["scenario_sample_time_s"], 0.002);
  for (const char* key : {"latency_p50_ms", "latency_p99_ms", "latency_max_ms", "late_cycles",
                          "faults", "rms_error_m", "final_error_m", "time_to_1cm_s", "stop_sent"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_TRUE(j["stop_sent"].get<bool>());
  std::string csv = ReadFile(dir / "run" / "steps.csv");
  EXPECT_NE(csv.find(",latency_ms,"), std::string::npos);
  EXPECT_GT(std::count(csv.begin(), csv.end(), '\n'), 200);
  EXPECT_NE(ReadFile(dir / "run" / "scenario.yaml").find("sample_time_s: 0.008"),
            std::string::npos);
  sim.Stop();
  std::string log = sim.log();
  EXPECT_NE(log.find("ok speedj(["), std::string::npos);
  // The last script line the simulator received is the stop.
  std::size_t last = log.rfind("script[");
  ASSERT_NE(last, std::string::npos);
  std::size_t stop = log.rfind("ok stopj(");
  EXPECT_NE(stop, std::string::npos);
  EXPECT_GT(stop, log.rfind("speedj("));
}

TEST(CliRunUr, DroppedConnectionExitsNonZeroWithTheReasonAndAStop) {
  fs::path dir = TempDir("drop");
  SimProcess sim({"--q0", "2.0943951023931953,0,0,0,0,0", "--fault", "disconnect@1s"},
                 dir / "sim.log");
  ASSERT_GT(sim.rtde(), 0) << sim.log();
  int rc =
      RunCli("run-ur " + kExperiment + " --robot 127.0.0.1 --rtde-port " +
                 std::to_string(sim.rtde()) + " --script-port " + std::to_string(sim.script()) +
                 " --rate 125 --duration-s 5 --watchdog-periods 50 --out " + (dir / "run").string(),
             dir / "run-ur.out");
  EXPECT_EQ(rc, 1);
  EXPECT_NE(ReadFile(dir / "run-ur.out").find("disconnected"), std::string::npos)
      << ReadFile(dir / "run-ur.out");
  nlohmann::json j = nlohmann::json::parse(ReadFile(dir / "run" / "summary.json"));
  EXPECT_EQ(j["end_reason"], "disconnected");
  EXPECT_EQ(j["exit_status"], 1);
  EXPECT_TRUE(j["stop_sent"].get<bool>()) << j["stop_detail"];
  EXPECT_GT(j["steps"].get<int>(), 60);  // about 1 s of 8 ms cycles logged before the drop
  sim.Stop();
  std::string log = sim.log();
  EXPECT_NE(log.find("event fault disconnect@1s"), std::string::npos);
  EXPECT_NE(log.find("script[2] ok stopj("), std::string::npos)
      << log.substr(log.size() > 2000 ? log.size() - 2000 : 0);
}

TEST(CliRunUr, DryRunSendsNoScript) {
  fs::path dir = TempDir("dry");
  SimProcess sim({}, dir / "sim.log");
  ASSERT_GT(sim.rtde(), 0);
  int rc =
      RunCli("run-ur " + kExperiment + " --robot 127.0.0.1 --rtde-port " +
                 std::to_string(sim.rtde()) + " --script-port " + std::to_string(sim.script()) +
                 " --rate 125 --duration-s 1 --dry-run --watchdog-periods 50 --out " +
                 (dir / "run").string(),
             dir / "run-ur.out");
  EXPECT_EQ(rc, 0) << ReadFile(dir / "run-ur.out");
  sim.Stop();
  EXPECT_EQ(sim.log().find("script["), std::string::npos);
}

TEST(CliRunUr, BadArgumentsAreRejectedBeforeConnecting) {
  fs::path dir = TempDir("bad");
  EXPECT_EQ(RunCli("run-ur " + kExperiment + " --robot 127.0.0.1 --rate 200 --out " +
                       (dir / "x").string(),
                   dir / "o1"),
            2);
  EXPECT_NE(ReadFile(dir / "o1").find("--rate"), std::string::npos) << ReadFile(dir / "o1");
  EXPECT_EQ(RunCli("ur-sim --fault explode@1s", dir / "o2"), 2);
  EXPECT_NE(ReadFile(dir / "o2").find("--fault"), std::string::npos) << ReadFile(dir / "o2");
  EXPECT_EQ(RunCli("ur-sim --q0 1,2,3", dir / "o3"), 2);
  EXPECT_NE(ReadFile(dir / "o3").find("--q0"), std::string::npos) << ReadFile(dir / "o3");
  EXPECT_FALSE(fs::exists(dir / "x"));
}

}  // namespace
