// `lyapac run-ur --set controller=ac-certified [--certificate FILE]` end to end against
// `lyapac ur-sim`: the verified controller behind the URScript wire (plant.actuator ideal: the
// line's 6 decimals and speedj's ramp at 40 rad/s², which ur-sim integrates) at 125 Hz (CB3
// UR10) and 500 Hz (UR10e). Every measured step stays within the certificate's residual bound W
// and the monitor never lets a cycle outside the proof pass: the run either stays with
// ac-certified or hands over to CLIK naming the assumption that failed (here: no decreasing
// command within the rate box u(k−1) ± a_c T). A certificate made for another set-up is refused
// naming the field; leaving the certified region trips the fallback. The certificates come from
// `lyapac certify` in the test over a small joint box (kSmallBox: P1 takes well under a second).
// The convergence runs go without --certificate: with one, the run hands over where it leaves
// the certified region (README "The verified controller on the arm"), which the region test
// below covers.
//
// Nothing here asserts a timing: the simulator runs on its simulated clock (--lockstep), the
// loop tolerates late packages (--watchdog-periods), and "converges" is judged on the logged
// error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/robot/cli_test_support.h"

namespace {

using namespace lyapac::test;

const std::string kSource = LYAPAC_SOURCE_DIR;
const std::string kExperimentQ0 = "2.0943951023931953,0,0,0,0,0";
const std::string kSimQ0 = "0,0,0,0,0,0";
// paper-sim's trajectory box of tests/cli/certify_cli_test (σ_min ≥ 0.2 there); it does not
// contain either start (q2 = 0).
const std::string kSmallBox =
    " --set certificate.joint_box_rad=[[-3.2,3.2],[-1.75,-1.6],[1.0,1.2],[0.6,0.8],[-1.0,-0.8],"
    "[-3.2,3.2]] --set certificate.sigma_min_m=0.1";

// The ball radius ρ_b [m] and the rate limit a_c [rad/s²] of the runs at each rate. At 500 Hz
// the scenario's 5e-5 m, with a_c = 5 (W = (a_c T + q)²/(2a) = 1.25e-6 rad). At 125 Hz (T = 8
// ms) the FK remainder bound ½T²H‖u‖² is 16× larger and (P2) of the certificate fails for small
// ‖e‖: ρ_b must exceed what the remainder of the reference's own feed-forward can cost, about
// ½ H (T ‖ẋ_d‖ / s)² (README, "Running on a UR arm"); measured, certify holds on the small box at
// ρ_b = 2e-3 m with a_c = 2 and fails with a_c = 5 and 10 (P2: the actuator margin for W).
std::string BallRadius(int rate) { return rate == 125 ? "2e-3" : "5e-5"; }
// The filter's rate limit a_c: below a/2 = 20 rad/s² (speedj's a = 40: the ramp's inverse).
std::string RateLimit(int /*rate*/) { return "15"; }
std::string Model(int rate) { return rate == 125 ? "ur10" : "ur10e"; }
std::string Scenario(const std::string& name) {
  return kSource + "/scenarios/paper-" + name + ".yaml";
}

// The --set list that makes a scenario the run's set-up at `rate` (T, model, ρ_b, the actuator
// behind the wire and its rate limit).
std::string SetUp(int rate, const std::string& ball, const std::string& actuator = "ideal") {
  return " --set sample_time_s=" + std::string(rate == 125 ? "0.008" : "0.002") +
         " --set robot.model=" + Model(rate) + " --set ac_certified.ball_radius_m=" + ball +
         " --set plant.actuator=" + actuator +
         " --set ac_certified.command_accel_rad_s2=" + RateLimit(rate);
}

// certify once per (scenario, rate, ball, extra, actuator) in this process; returns
// certificate.json. `extra` comes after kSmallBox (a later --set of the box replaces it).
fs::path Certificate(const std::string& scenario, int rate, const std::string& ball,
                     const std::string& extra = "", const std::string& actuator = "ideal") {
  static std::map<std::string, fs::path> made;
  const std::string key =
      scenario + "/" + std::to_string(rate) + "/" + ball + "/" + extra + "/" + actuator;
  if (auto it = made.find(key); it != made.end()) return it->second;
  const fs::path dir = TempDir("cert_" + std::to_string(made.size()));
  const int rc = RunCli("certify " + Scenario(scenario) + SetUp(rate, ball, actuator) + kSmallBox +
                            extra + " --threads 1 --out " + (dir / "cert").string(),
                        dir / "certify.out");
  EXPECT_EQ(rc, 0) << ReadFile(dir / "certify.out");
  made[key] = dir / "cert" / "certificate.json";
  return made[key];
}

struct RunResult {
  int rc = -1;
  std::string output;
  nlohmann::json summary;
  fs::path dir;  // the run's files: run-ur.out, run/ (summary.json, steps.csv)
};

// ac-certified on a fresh ur-sim (model and rate of `rate`) from q0, with the certificate
// when one is given.
// `actuator` is the run's plant.actuator; sim_extra goes to ur-sim (its --actuator ...).
RunResult RunCertified(const std::string& scenario, int rate, const std::string& q0,
                       const fs::path& certificate, double duration_s, const std::string& name,
                       const std::string& actuator = "ideal",
                       const std::vector<std::string>& sim_extra = {},
                       const std::string& run_extra = "") {
  const fs::path dir = TempDir(name);
  // The simulated clock: a tick per answered package, so a loaded host cannot insert gaps
  // (which no one-step claim covers) into what is tested here.
  std::vector<std::string> sim_args = {"--model", Model(rate), "--rate",    std::to_string(rate),
                                       "--q0",    q0,          "--lockstep"};
  sim_args.insert(sim_args.end(), sim_extra.begin(), sim_extra.end());
  SimProcess sim(sim_args, dir / "sim.log");
  RunResult r;
  r.dir = dir;
  if (sim.rtde() <= 0) {
    ADD_FAILURE() << sim.log();
    return r;
  }
  // Late packages: the watchdog allows half a second without a fresh state.
  const int watchdog = rate / 2;
  r.rc =
      RunCli("run-ur " + Scenario(scenario) + " --robot 127.0.0.1 --rtde-port " +
                 std::to_string(sim.rtde()) + " --script-port " + std::to_string(sim.script()) +
                 " --rate " + std::to_string(rate) + " --duration-s " + std::to_string(duration_s) +
                 " --watchdog-periods " + std::to_string(watchdog) + " --simulated-clock" +
                 " --set controller=ac-certified" + SetUp(rate, BallRadius(rate), actuator) +
                 run_extra + (certificate.empty() ? "" : " --certificate " + certificate.string()) +
                 " --out " + (dir / "run").string(),
             dir / "run-ur.out");
  r.output = ReadFile(dir / "run-ur.out");
  if (fs::exists(dir / "run" / "summary.json")) {
    r.summary = nlohmann::json::parse(ReadFile(dir / "run" / "summary.json"));
  }
  return r;
}

struct Case {
  std::string scenario;
  int rate;
  std::string q0;
  bool stays_verified;  ///< measured: the whole run stays with ac-certified
};

class CliRunUrCertified : public ::testing::TestWithParam<Case> {};

TEST_P(CliRunUrCertified, ConvergesInsideTheProofOrHandsOverNamingTheAssumption) {
  const Case& c = GetParam();
  const RunResult r = RunCertified(c.scenario, c.rate, c.q0, fs::path(), 6.0,
                                   "conv_" + c.scenario + std::to_string(c.rate));
  ASSERT_EQ(r.rc, 0) << r.output;
  const nlohmann::json& j = r.summary;
  EXPECT_EQ(j["end_reason"], "completed");
  EXPECT_EQ(j["speed_limit_violations"], 0);
  const nlohmann::json& m = j["monitor"];
  EXPECT_EQ(m["trips"], "dv,growth,region,actuator");
  const nlohmann::json& f = m["filter"];
  EXPECT_TRUE(f["enabled"].get<bool>());
  EXPECT_EQ(f["radius_source"], "filter ball_radius_m");
  EXPECT_EQ(f["radius_m"].get<double>(), std::stod(BallRadius(c.rate)));
  EXPECT_FALSE(f["region"]["enabled"].get<bool>());
  // While ac-certified was in control: ΔV < 0 outside the ball at every measured step, and every
  // measured step q(k+1) − q(k) − T u_plant(k) within W (ur-sim's speedj is the ideal actuator,
  // whose ramp the filter models: W = 0, and the residual is the rounding of the difference,
  // at most 4ε(|q(k+1)| + |q(k)| + T|u|) < 4 · 2.3e-16 · (4π + 1) ≈ 1.2e-14 rad).
  EXPECT_GT(f["dv_outside_radius"].get<long>(), 100);
  EXPECT_EQ(f["dv_nonnegative_outside_radius"], 0);
  const nlohmann::json& a = f["actuator"];
  EXPECT_EQ(a["residual_bound_rad"].get<double>(), 0.0);
  EXPECT_GT(a["steps_checked"].get<long>(), 100);
  EXPECT_EQ(a["steps_outside"], 0);
  EXPECT_LE(a["max_residual_rad"].get<double>(), 1.2e-14);
  EXPECT_EQ(a["speed_scaled_cycles"], 0);
  // The arm starts at rest: the first steps may have no decreasing command in the rate box.
  EXPECT_GE(a["proof_start_step"].get<int>(), 0);
  EXPECT_LE(a["proof_start_step"].get<int>(), 5);
  if (c.stays_verified) {
    EXPECT_FALSE(m["fallback_engaged"].get<bool>()) << m["fallback_reason"];
    EXPECT_EQ(m["active_controller_at_end"], "ac-certified");
    EXPECT_EQ(a["filter_infeasible_cycles"], 0);
    EXPECT_EQ(j["raw_limit_exceedances"], 0);  // the filter's output is within the limits
  } else if (m["fallback_engaged"].get<bool>()) {
    EXPECT_EQ(m["fallback_trip_flags"], "actuator_trip");
    EXPECT_NE(m["fallback_reason"].get<std::string>().find("rate box"), std::string::npos)
        << m["fallback_reason"];
    EXPECT_EQ(a["filter_infeasible_cycles"], 1);
    EXPECT_EQ(m["active_controller_at_end"], "clik");
    std::cerr << "note: handed over to CLIK at step " << m["fallback_step"] << ": "
              << m["fallback_reason"] << "\n";
  }
  // The paper's ΔL_c is still evaluated, for comparison, without tripping.
  EXPECT_TRUE(m["lyapunov"]["enabled"].get<bool>());
  EXPECT_GT(m["lyapunov"]["cycles_evaluated"].get<long>(), 0);
  EXPECT_TRUE(j["certificate"].is_null());
  // Convergence (through CLIK after a handover).
  EXPECT_LT(j["final_error_m"].get<double>(), 0.01);
  ASSERT_TRUE(j["time_to_1cm_s"].is_number()) << j.dump(2);
  EXPECT_LT(j["time_to_1cm_s"].get<double>(), 5.0);
}

// Measured (lockstep, 6 s): with the ramp modelled and a_c = 15 rad/s² all four stay with
// ac-certified (at a_c = 2 @125 Hz and 5 @500 Hz, with the ramp in W, three handed over when the
// decrease needed a faster change than a_c allowed: sim 125 Hz at step 133, experiment 125 Hz at
// 186, sim 500 Hz at 349).
INSTANTIATE_TEST_SUITE_P(Loopback, CliRunUrCertified,
                         ::testing::Values(Case{"experiment", 125, kExperimentQ0, true},
                                           Case{"sim", 125, kSimQ0, true},
                                           Case{"experiment", 500, kExperimentQ0, true},
                                           Case{"sim", 500, kSimQ0, true}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return i.param.scenario + std::to_string(i.param.rate) + "Hz";
                         });

// Refusals happen before anything connects: no simulator is needed (the port is never used).
int RunUrWith(int rate, const std::string& model, const std::string& ball, const fs::path& cert,
              const fs::path& out) {
  return RunCli(
      "run-ur " + Scenario("experiment") + " --robot 127.0.0.1 --rtde-port 1 --rate " +
          std::to_string(rate) + " --set controller=ac-certified --set robot.model=" + model +
          " --set ac_certified.ball_radius_m=" + ball +
          " --set plant.actuator=ideal --set ac_certified.command_accel_rad_s2=" + RateLimit(rate) +
          " --certificate " + cert.string() + " --out " + (out.parent_path() / "never").string(),
      out);
}

TEST(CliRunUrCertificate, OneMadeForAnotherSetUpIsRefusedNamingTheField) {
  const fs::path dir = TempDir("refuse");
  // Made at T = 2 ms (500 Hz, UR10e), used at 125 Hz on the same model: T differs.
  const fs::path cert500 = Certificate("experiment", 500, BallRadius(500));
  EXPECT_EQ(RunUrWith(125, "ur10e", BallRadius(500), cert500, dir / "t.out"), 2);
  EXPECT_NE(ReadFile(dir / "t.out").find("filter.sample_time_s"), std::string::npos)
      << ReadFile(dir / "t.out");
  // ... at 500 Hz on the CB3 model: the model differs.
  EXPECT_EQ(RunUrWith(500, "ur10", BallRadius(500), cert500, dir / "m.out"), 2);
  EXPECT_NE(ReadFile(dir / "m.out").find("model.name"), std::string::npos)
      << ReadFile(dir / "m.out");
  // ... with another ball radius: a filter constant differs.
  EXPECT_EQ(RunUrWith(500, "ur10e", "1e-4", cert500, dir / "b.out"), 2);
  EXPECT_NE(ReadFile(dir / "b.out").find("filter.ball_radius_m"), std::string::npos)
      << ReadFile(dir / "b.out");
  // A certificate that does not hold.
  nlohmann::json j = nlohmann::json::parse(ReadFile(cert500));
  j["holds"] = false;
  { std::ofstream(dir / "not-holding.json") << j.dump(); }
  EXPECT_EQ(RunUrWith(500, "ur10e", BallRadius(500), dir / "not-holding.json", dir / "h.out"), 2);
  EXPECT_NE(ReadFile(dir / "h.out").find("holds"), std::string::npos) << ReadFile(dir / "h.out");
  EXPECT_FALSE(fs::exists(dir / "never"));
}

// A start outside the certified region is refused before any command (it used to fall back to
// CLIK at step 0), naming the joint and the box's bound.
TEST(CliRunUrCertificate, AStartOutsideTheCertifiedRegionIsRefusedNamingTheJoint) {
  // A holding certificate whose joint box excludes the experiment's start (q2 = 0).
  const fs::path cert = Certificate("experiment", 500, BallRadius(500));
  const RunResult r = RunCertified("experiment", 500, kExperimentQ0, cert, 2.0, "region");
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_EQ(r.summary["end_reason"], "start_outside_region") << r.output;
  EXPECT_EQ(r.summary["commands_sent"], 0);
  EXPECT_NE(r.output.find("q2 (upper_arm) = 0 rad above the box's upper bound -1.6 rad"),
            std::string::npos)
      << r.output;
  const nlohmann::json& m = r.summary["monitor"];
  EXPECT_FALSE(m["fallback_engaged"].get<bool>());
  // The certificate is recorded.
  const nlohmann::json& c = r.summary["certificate"];
  EXPECT_TRUE(c["holds"].get<bool>());
  EXPECT_EQ(c["radius_m"].get<double>(), std::stod(BallRadius(500)));
  EXPECT_EQ(c["path"], cert.string());
  EXPECT_EQ(c["region"]["joint_leaves"], c["region"]["joint_leaves_proved"]);
}

// README's CB3 set-up ("The verified controller on the arm"): its box, s = 0.15 and the keys
// both certify and run-ur take (the null-space term, α and the decrease cap), ρ_b = 1 mm.
const std::string kReadmeCb3Keys =
    " --set ac_certified.ball_radius_m=1e-3 --set ac_certified.nullspace_sigma_gain=2"
    " --set ac_certified.alpha=0.02 --set ac_certified.decrease_cap_m_s=0.1";
const std::string kReadmeCb3Certify =
    " --set certificate.joint_box_rad=[[-6.283185307179586,6.283185307179586],[-2.1,0.1],"
    "[-0.1,2.2],[-1.2,1.0],[-1.6,0.15],[-6.283185307179586,6.283185307179586]]"
    " --set certificate.sigma_min_m=0.15" +
    kReadmeCb3Keys;

// A completed run with ac-certified in control at each of its `cycles` cycles: no fallback, no
// cycle outside the region, more than `min_dv` cycles checked outside r and ΔV < 0 on all.
void ExpectInControlThroughout(const RunResult& r, long cycles, long min_dv) {
  EXPECT_EQ(r.summary["end_reason"], "completed");
  const nlohmann::json& m = r.summary["monitor"];
  EXPECT_FALSE(m["fallback_engaged"].get<bool>()) << m["fallback_reason"];
  EXPECT_EQ(m["active_controller_at_end"], "ac-certified");
  const nlohmann::json& f = m["filter"];
  EXPECT_EQ(f["region"]["cycles_checked"], cycles);
  EXPECT_EQ(f["region"]["cycles_outside"], 0);
  EXPECT_GT(f["dv_outside_radius"].get<long>(), min_dv);
  EXPECT_EQ(f["dv_nonnegative_outside_radius"], 0);
}

// The paper's experiment on a CB3 UR10 whose commands act a period late (ur-cb3: latency 1,
// noise 1e-6 rad per period): the filter predicts the state a period ahead, the certificate
// (W = the noise, 1e-6 rad) holds at ρ_b = 1 mm with s = 0.15 over README's box and states a
// certified time to 1 cm of 13.4 s (the decrease cap), and the 20 s run (the paper's duration)
// stays with ac-certified at every cycle: no region or actuator trip, no ΔV ≥ 0 outside r, every
// measured residual within W.
TEST(CliRunUrCertificate, ACb3ArmWithALatencyStaysInsideItsCertificate) {
  const fs::path cert = Certificate("experiment", 125, "1e-3", kReadmeCb3Certify, "ur-cb3");
  const nlohmann::json cj = nlohmann::json::parse(ReadFile(cert));
  EXPECT_EQ(cj["filter"]["latency_periods"], 1);
  EXPECT_EQ(cj["filter"]["residual_bound_rad"].get<double>(), 1e-6);
  EXPECT_EQ(cj["radius_m"].get<double>(), 1e-3);
  EXPECT_GT(cj["filter"]["decrease_step"].get<double>(), 0.0);
  EXPECT_TRUE(cj["runs_covered"].get<bool>());
  ASSERT_TRUE(cj["rate"]["holds"].get<bool>()) << cj["rate"].dump(2);
  EXPECT_LT(cj["rate"]["t_cert_s"].get<double>(), 14.0);
  const RunResult r = RunCertified("experiment", 125, kExperimentQ0, cert, 20.0, "cb3", "ur-cb3",
                                   {"--actuator", "ur-cb3"}, kReadmeCb3Keys);
  ASSERT_EQ(r.rc, 0) << r.output;
  const nlohmann::json& j = r.summary;
  ExpectInControlThroughout(r, 2500, 100);
  const nlohmann::json& f = j["monitor"]["filter"];
  EXPECT_TRUE(f["region"]["enabled"].get<bool>());
  const nlohmann::json& a = f["actuator"];
  EXPECT_EQ(a["residual_bound_rad"].get<double>(), 1e-6);
  EXPECT_GT(a["steps_checked"].get<long>(), 2400);
  EXPECT_EQ(a["steps_outside"], 0);
  EXPECT_GT(a["max_residual_rad"].get<double>(), 0.0);  // the noise is there
  EXPECT_EQ(a["filter_infeasible_cycles"], 0);
  ASSERT_TRUE(j["time_to_1cm_s"].is_number()) << j.dump(2);
  EXPECT_LT(j["time_to_1cm_s"].get<double>(), 3.0);
  std::cerr << "note: time_to_1cm_s " << j["time_to_1cm_s"] << ", max residual "
            << a["max_residual_rad"] << " rad\n";
}

// The paper's experiment on a UR10e at 500 Hz (ur-e-series: latency 1, noise 1e-6 rad), README's
// e-Series set-up (ρ_b = 1e-4 m, s = 0.15, the box of README's CB3 run, α = 0.01, a cap of 0.15
// m/s). Without the null-space term the offline run's σ_min(J_pos) falls from 0.24 to 0.07 as
// the ellipse turns about the base and the run leaves the certified region (at 10.6 s with
// s = 0.1; the arm's run fell back to CLIK there); with nullspace_sigma_gain = 2 it stays, the
// certificate (base depth 16: 29 % of the box's regular volume) covers it and states t_cert =
// 8.5 s, and the 20 s run stays with ac-certified at every cycle: no region or actuator trip, no
// ΔV ≥ 0 outside r.
TEST(CliRunUrCertificate, AnESeriesArmAt500HzStaysInItsRegionWithTheNullspaceTerm) {
  const std::string box =
      " --set certificate.joint_box_rad=[[-6.283185307179586,6.283185307179586],[-2.1,0.1],"
      "[-0.1,2.2],[-1.2,1.0],[-1.6,0.15],[-6.283185307179586,6.283185307179586]]"
      " --set certificate.sigma_min_m=0.15";
  const std::string keys =
      " --set ac_certified.ball_radius_m=1e-4 --set ac_certified.alpha=0.01"
      " --set ac_certified.decrease_cap_m_s=0.15";
  const std::string gain = " --set ac_certified.nullspace_sigma_gain=2";
  const nlohmann::json without = nlohmann::json::parse(
      ReadFile(Certificate("experiment", 500, "1e-4", box + keys, "ur-e-series")));
  ASSERT_TRUE(without["holds"].get<bool>());
  ASSERT_EQ(without["runs"].size(), 1u);
  EXPECT_FALSE(without["runs_covered"].get<bool>()) << without["runs"][0].dump(2);
  const fs::path cert =
      Certificate("experiment", 500, "1e-4", box + keys + gain + " --base-depth 16", "ur-e-series");
  const nlohmann::json cj = nlohmann::json::parse(ReadFile(cert));
  ASSERT_TRUE(cj["holds"].get<bool>());
  EXPECT_TRUE(cj["runs_covered"].get<bool>()) << cj["runs"][0].dump(2);
  ASSERT_TRUE(cj["rate"]["holds"].get<bool>()) << cj["rate"].dump(2);
  EXPECT_LT(cj["rate"]["t_cert_s"].get<double>(), 9.0);
  const RunResult r = RunCertified("experiment", 500, kExperimentQ0, cert, 20.0, "e500",
                                   "ur-e-series", {"--actuator", "ur-e-series"}, keys + gain);
  ASSERT_EQ(r.rc, 0) << r.output;
  const nlohmann::json& j = r.summary;
  ExpectInControlThroughout(r, 10000, 1000);
  const nlohmann::json& f = j["monitor"]["filter"];
  EXPECT_EQ(f["actuator"]["steps_outside"], 0);
  EXPECT_EQ(f["actuator"]["filter_infeasible_cycles"], 0);
  ASSERT_TRUE(j["time_to_1cm_s"].is_number()) << j.dump(2);
  EXPECT_LT(j["time_to_1cm_s"].get<double>(), 3.0);
  std::cerr << "note: time_to_1cm_s " << j["time_to_1cm_s"] << "\n";
}

// A run that leaves its certificate's region mid-run: README's CB3 set-up with the box's q3 cut
// to [-0.1, 1.0] rad (certify holds; offline, the run passes q3 = 1 rad at step 58 and reaches
// 1.78). The monitor hands over to CLIK at the first step outside, naming the joint box, after
// ac-certified was in control (the start is inside, so it is not refused).
TEST(CliRunUrCertificate, LeavingTheCertifiedRegionMidRunTripsTheFallback) {
  const std::string box =
      " --set certificate.joint_box_rad=[[-6.283185307179586,6.283185307179586],[-2.1,0.1],"
      "[-0.1,1.0],[-0.1,1.0],[-1.6,0.15],[-6.283185307179586,6.283185307179586]]";
  const fs::path cert = Certificate("experiment", 125, "2e-3", box, "ur-cb3");
  const RunResult r = RunCertified("experiment", 125, kExperimentQ0, cert, 2.0, "leave", "ur-cb3",
                                   {"--actuator", "ur-cb3"});
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_EQ(r.summary["end_reason"], "completed");
  const nlohmann::json& m = r.summary["monitor"];
  ASSERT_TRUE(m["fallback_engaged"].get<bool>()) << r.output;
  const long step = m["fallback_step"].get<long>();
  // Offline the run leaves at step 58; the arm's ramp and latency move it by a few steps.
  EXPECT_GT(step, 30) << m.dump(2);
  EXPECT_LT(step, 120) << m.dump(2);
  EXPECT_NE(m["fallback_reason"].get<std::string>().find("joint box"), std::string::npos)
      << m["fallback_reason"];
  EXPECT_EQ(m["fallback_trip_flags"], "region_trip");
  EXPECT_EQ(m["active_controller_at_end"], "clik");
  EXPECT_EQ(m["filter"]["region"]["first_outside"], "joint_box");
  EXPECT_EQ(m["filter"]["region"]["first_outside_step"].get<long>(), step);
  EXPECT_EQ(m["filter"]["dv_nonnegative_outside_radius"], 0);
  std::cerr << "note: fallback at step " << step << ": " << m["fallback_reason"] << "\n";
}

// A CB3 certificate against an arm with twice the latency it assumes (ur-sim
// --actuator-latency-periods 2): the prediction is a period short, the first measured step after
// the command changes is off T u_acting by about T·a_c T ≫ W, and the monitor hands over to CLIK
// within a few cycles, naming the actuator.
TEST(CliRunUrCertificate, AnArmWithTwiceTheLatencyTripsTheActuatorCheck) {
  // README's earlier CB3 set-up (ρ_b = 2 mm, s = 0.1, q4 ≥ −0.1): its region is wide enough
  // around the run that the actuator check, the subject here, trips first (with README's s =
  // 0.15 certificate the drifting arm leaves the region on the same cycle).
  const std::string box =
      " --set certificate.joint_box_rad=[[-6.283185307179586,6.283185307179586],[-2.1,0.1],"
      "[-0.1,2.2],[-0.1,1.0],[-1.6,0.15],[-6.283185307179586,6.283185307179586]]";
  const fs::path cert = Certificate("experiment", 125, "2e-3", box, "ur-cb3");
  const RunResult r = RunCertified("experiment", 125, kExperimentQ0, cert, 2.0, "cb3x2", "ur-cb3",
                                   {"--actuator", "ur-cb3", "--actuator-latency-periods", "2"});
  ASSERT_EQ(r.rc, 0) << r.output;
  const nlohmann::json& m = r.summary["monitor"];
  ASSERT_TRUE(m["fallback_engaged"].get<bool>());
  EXPECT_LE(m["fallback_step"].get<int>(), 5);
  EXPECT_EQ(m["fallback_trip_flags"], "actuator_trip");
  EXPECT_NE(m["fallback_reason"].get<std::string>().find("actuator: joint"), std::string::npos)
      << m["fallback_reason"];
  EXPECT_EQ(m["active_controller_at_end"], "clik");
}

// The loop's timing (robot/control_loop.h timing_check, robot/monitor.h MarkOffSchedule): six
// packages lost at 3 s (ur-sim lose, in robot time on the simulated clock) leave a gap of 7
// periods, longer than speedj's t (4 periods): the last speedj ran out and the arm decelerated by
// itself, which the prediction (holding the last command) does not model: with the restart
// disabled this run handed over to CLIK on the second cycle after the gap (363 filtered cycles;
// a 60 s wall-clock ur5e run did the same, 1.7e-4 rad off T v, on `actuator`). The loop
// brakes the arm with stopj to rest, restarts ac-certified from rest, and the cycles through the
// rest are off the schedule, not differenced: the run stays with ac-certified, no residual
// outside W, no ΔV ≥ 0 outside r. With speedj's t at 16 periods the same gap is bridged by the
// last speedj, and nothing restarts.
TEST(CliRunUrCertificate, AGapLongerThanSpeedjsTBrakesAndRestartsFromRestInsideTheProof) {
  const fs::path cert = Certificate("experiment", 125, "1e-3", kReadmeCb3Certify, "ur-cb3");
  for (const int t_periods : {4, 16}) {
    const RunResult r =
        RunCertified("experiment", 125, kExperimentQ0, cert, 6.0, "gap" + std::to_string(t_periods),
                     "ur-cb3", {"--actuator", "ur-cb3", "--fault", "lose@3s:6"},
                     kReadmeCb3Keys + " --speedj-time-periods " + std::to_string(t_periods));
    ASSERT_EQ(r.rc, 0) << r.output;
    const nlohmann::json& j = r.summary;
    SCOPED_TRACE("speedj t = " + std::to_string(t_periods) + " periods");
    EXPECT_EQ(j["missed_periods"], 6);
    ExpectInControlThroughout(r, j["cycles"].get<long>(), 100);
    const nlohmann::json& f = j["monitor"]["filter"];
    EXPECT_EQ(f["actuator"]["steps_outside"], 0);
    EXPECT_GT(f["actuator"]["steps_checked"].get<long>(), 700);
    const nlohmann::json& t = f["timing"];
    EXPECT_FALSE(t["checked"].get<bool>());  // --simulated-clock: packages are not dated
    // steps.csv: the step after the gap (t jumps by 7 periods) and the cycles that braked.
    std::ifstream csv(r.dir / "run" / "steps.csv");
    std::string line;
    std::getline(csv, line);
    std::vector<std::string> header;
    for (std::stringstream h(line); std::getline(h, header.emplace_back(), ',');) {
    }
    const auto col = [&](const std::string& name) {
      return std::find(header.begin(), header.end(), name) - header.begin();
    };
    const std::ptrdiff_t c_t = col("t"), c_braking = col("braking");
    ASSERT_LT(c_braking, static_cast<std::ptrdiff_t>(header.size()) - 1);
    int after_gap = -1, braked = 0, first_braked = -1;
    double t_prev = -1.0;
    while (std::getline(csv, line)) {
      std::vector<std::string> v;
      for (std::stringstream row(line); std::getline(row, v.emplace_back(), ',');) {
      }
      const double t_s = std::stod(v[c_t]);
      const int k = static_cast<int>(std::lround(t_s / 0.008));
      if (t_prev >= 0.0 && t_s - t_prev > 1.5 * 0.008) after_gap = k;
      if (v[c_braking] == "1" && braked++ == 0) first_braked = k;
      t_prev = t_s;
    }
    ASSERT_GT(after_gap, 0);
    if (t_periods == 4) {
      EXPECT_EQ(t["restarts"], 1);
      EXPECT_EQ(t["first_restart_step"], after_gap);
      EXPECT_EQ(first_braked, after_gap);
      EXPECT_EQ(t["off_schedule_cycles"].get<long>(), braked + 1);  // and the restart's cycle
      // Braking: ceil(max|u| / (a T)) + 3 cycles with a = 40 rad/s², T = 8 ms, |u| < 0.32 rad/s.
      EXPECT_GE(t["off_schedule_cycles"].get<long>(), 3);
      EXPECT_LE(t["off_schedule_cycles"].get<long>(), 5);
    } else {
      EXPECT_EQ(t["restarts"], 0);
      EXPECT_EQ(t["off_schedule_cycles"], 0);
      EXPECT_EQ(braked, 0);
    }
  }
}

}  // namespace
