// run-ur and ur-sim: the robot loop against a UR controller and the loopback simulator.
#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli/commands.h"
#include "controller/lyapunov_filter.h"
#include "controller/registry.h"
#include "controller/simulation.h"
#include "lyapunov/certificate.h"
#include "lyapunov/online_lyapunov.h"
#include "reports/run_directory.h"
#include "reports/run_ur_report.h"
#include "reports/simulation_report.h"
#include "robot/control_loop.h"
#include "robot/monitor.h"
#include "robot/preflight.h"
#include "robot/realtime.h"
#include "scenarios/calibration_file.h"
#include "scenarios/scenario.h"
#include "ur/actuator.h"
#include "ur/calibration.h"
#include "ur_sim/fault.h"
#include "ur_sim/ur_sim.h"
#include "verify/constants.h"
#include "verify/lyapunov.h"

namespace lyapac::cli {

namespace {

std::atomic<bool> g_interrupted{false};

extern "C" void OnSignal(int) { g_interrupted.store(true); }

void InstallSignalHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void CheckRate(double rate) {
  if (rate != 125.0 && rate != 500.0) {
    throw std::invalid_argument("--rate: expected 125 or 500, got " + std::to_string(rate));
  }
}

struct RunUrArgs {
  std::string scenario;
  std::string robot;
  int rtde_port = 30004;
  int script_port = 30002;
  int dashboard_port = -1;  // default: 29999, or no dashboard checks for a loopback robot
  bool no_preflight = false;
  double rate = 125.0;
  double duration_s = -1.0;
  bool dry_run = false;
  std::string out;
  std::string controller;
  std::string fallback = "clik";
  std::string monitor = "fallback";
  double uub_radius_m = 0.02;
  std::string uub_from;
  int monitor_increase_steps = 5;
  std::string monitor_trips;  // empty: robot::DefaultMonitorTrips of the controller
  std::string certificate;
  std::string lyapunov_cost_to_go = "critic";
  bool no_design_constants = false;
  double watchdog_ms = 50.0;
  double watchdog_periods = 0.0;  // > 0: --watchdog-periods given, overrides watchdog_ms
  int stale_packages = 2;
  double speedj_accel = 40.0;
  double speedj_time_periods = 4.0;
  double deadline_fraction = 0.5;
  bool simulated_clock = false;  // --simulated-clock: no timing check (ur-sim --lockstep)
  bool no_realtime = false;
  std::vector<std::string> overrides;
  std::string calibration;              // --calibration FILE: robot.calibration of the run
  bool calibration_from_robot = false;  // read KinematicsInfo over the primary interface
  int primary_port = 30001;
};

struct UrSimArgs {
  std::string bind = "127.0.0.1";
  int rtde_port = 30004;
  int script_port = 30002;
  int dashboard_port = 29999;
  int primary_port = -1;  // default: 30001, or 0 (a free port) when --rtde-port is 0
  std::string software_version;
  std::string model = "ur10";
  double rate = 0.0;
  std::vector<double> q0;
  std::string fault;
  double max_runtime_s = 0.0;
  double unlock_delay_s = 5.0;
  int realtime_priority = 80;
  std::string remote_control = "on";
  double speed_slider = 1.0;
  bool lockstep = false;
  std::string calibration;
  std::string actuator = "ideal";
  int actuator_latency = -1;  // -1: the preset's
  double actuator_time_constant = -1.0;
  std::uint64_t actuator_seed = 1;
};

std::uint16_t Port(int p, const char* flag) {
  if (p < 0 || p > 65535) {
    throw std::invalid_argument(std::string(flag) + ": expected a port 0..65535, got " +
                                std::to_string(p));
  }
  return static_cast<std::uint16_t>(p);
}

// One source of calibration: --calibration, --calibration-from-robot or robot.calibration.
void CheckCalibrationSources(const RunUrArgs& a, const scenarios::Scenario& file_scenario) {
  const bool in_scenario = file_scenario.model.is_calibrated();
  if (a.calibration_from_robot && !a.calibration.empty()) {
    throw std::invalid_argument(
        "--calibration-from-robot: cannot be combined with --calibration (give one source)");
  }
  const std::string where = in_scenario ? file_scenario.model.calibration->source : std::string();
  if (in_scenario && a.calibration_from_robot) {
    throw std::invalid_argument(
        "--calibration-from-robot: the scenario already sets robot.calibration (" + where +
        "); remove it (or --set robot.calibration=) or drop --calibration-from-robot");
  }
  if (in_scenario && !a.calibration.empty()) {
    throw std::invalid_argument("--calibration: the scenario already sets robot.calibration (" +
                                where + "); give one of them");
  }
}

// The scenario file with its --set overrides, at the robot period: on hardware the controller's
// T is the robot's period, so the file's sample time is replaced (an override of the exact
// number, so that trained weights, which must match T, are checked at the period they run at).
// --calibration gives the arm's calibrated model, as robot.calibration would.
// *file_sample_time_s: the file's own T (read without the weights, which may not match it).
scenarios::Scenario ScenarioAtRobotPeriod(const RunUrArgs& a, double T,
                                          double* file_sample_time_s) {
  std::vector<std::string> ov = a.overrides;
  ov.push_back("ac_certified.weights=''");
  *file_sample_time_s = scenarios::LoadScenario(a.scenario, ov).common.sample_time_s;
  ov = a.overrides;
  char period[64];
  std::snprintf(period, sizeof period, "sample_time_s=%.17g", T);
  ov.push_back(period);
  scenarios::Scenario s = scenarios::LoadScenario(a.scenario, ov);
  CheckCalibrationSources(a, s);
  if (!a.calibration.empty()) {
    const std::string path = std::filesystem::absolute(a.calibration).lexically_normal().string();
    s.model = ur::ApplyCalibration(s.model, scenarios::LoadCalibrationFile(path));
  }
  s.common.sample_time_s = T;
  s.Validate();
  return s;
}

// The run's scenario: the file's at the robot period, its duration replaced by --duration-s and
// its controller by --controller.
scenarios::Scenario RobotScenario(const RunUrArgs& a, const scenarios::Scenario& at_period) {
  scenarios::Scenario s = at_period;
  if (a.duration_s >= 0.0) {
    if (!(a.duration_s > 0.0)) throw std::invalid_argument("--duration-s: expected a value > 0");
    s.duration_s = a.duration_s;
  }
  if (!a.controller.empty()) s.controller = a.controller;
  s.Validate();
  return s;
}

// --fallback: a registered controller that neither learns nor filters (a baseline: clik, dls,
// jt) or none; none too when it is the scenario's controller itself.
std::unique_ptr<controller::KinematicController> MakeFallback(const RunUrArgs& a,
                                                              const scenarios::Scenario& s) {
  std::unique_ptr<controller::KinematicController> fallback;
  if (a.fallback == "none") return fallback;
  std::string baselines;
  for (const controller::ControllerEntry& e : controller::Controllers()) {
    if (!e.learns && !e.filtered) baselines += e.name + ", ";
  }
  const controller::ControllerEntry* entry = controller::FindController(a.fallback);
  if (!entry || entry->learns || entry->filtered) {
    throw std::invalid_argument("--fallback: expected " + baselines + "or none, got '" +
                                a.fallback + "'");
  }
  if (a.fallback != s.controller) fallback = controller::MakeController(s, a.fallback);
  return fallback;
}

// The loop's options from the arguments, but the monitor's (SetMonitorOptions).
robot::LoopOptions LoopOptionsFor(const RunUrArgs& a, const scenarios::Scenario& s) {
  robot::LoopOptions lo;
  lo.host = a.robot;
  lo.rtde_port = Port(a.rtde_port, "--rtde-port");
  lo.script_port = Port(a.script_port, "--script-port");
  lo.rate_hz = a.rate;
  lo.duration_s = s.duration_s;
  lo.dry_run = a.dry_run;
  lo.watchdog_ms = a.watchdog_periods > 0.0 ? a.watchdog_periods * 1e3 / a.rate : a.watchdog_ms;
  lo.stale_packages_limit = a.stale_packages;
  lo.speedj_accel_rad_s2 = a.speedj_accel;
  lo.speedj_time_periods = a.speedj_time_periods;
  lo.deadline_fraction = a.deadline_fraction;
  lo.timing_check = !a.simulated_clock;
  // A start away from the scenario's q0 (e.g. a second run against the same ur-sim) is said
  // before the first command.
  lo.expected_start_q_rad = s.q0;
  lo.on_start_offset = [](const std::string& offset) {
    std::cerr << "warning: run-ur: the arm does not start at the scenario's q0: " << offset
              << " (the run starts from here; a second run against the same ur-sim starts where "
                 "the first ended)\n";
  };
  return lo;
}

// The runtime monitor's options from the arguments; with --uub-from, the design constants of that
// lyapac verify run (at T) and their r_e (eq. 22) as the UUB radius. Records the sources.
void SetMonitorOptions(const RunUrArgs& a, const scenarios::Scenario& s, double T,
                       const controller::KinematicController& primary,
                       robot::RuntimeMonitor::Options* m, reports::RunUrSetup* setup) {
  m->action = robot::MonitorActionFromString(a.monitor);
  m->Q = s.common.Q;
  m->uub_radius_m = a.uub_radius_m;
  setup->uub_radius_source = "--uub-radius-m";
  if (!a.uub_from.empty()) {
    std::ifstream in(a.uub_from);
    if (!in) throw std::invalid_argument("--uub-from: cannot read '" + a.uub_from + "'");
    std::stringstream text;
    text << in.rdbuf();
    // Checks the layout, T and a finite r_e (UubRadiusFromDesignConstants), then reads it all.
    m->constants = lyapunov::DesignConstantsFromVerifyJson(text.str(), T);
    m->uub_radius_m = m->constants->r_e;
    setup->uub_radius_source = "eq. 22 r_e from " + a.uub_from;
    setup->constants_source = "--uub-from " + a.uub_from;
  }
  m->max_increase_steps = a.monitor_increase_steps;
  robot::SetMonitorTrips(
      a.monitor_trips.empty() ? robot::DefaultMonitorTrips(primary) : a.monitor_trips, m);
  try {
    m->lyapunov.cost_to_go = lyapunov::CostToGoFromString(a.lyapunov_cost_to_go);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--lyapunov-cost-to-go: ") + e.what());
  }
  std::string why;
  if (!m->lyapunov.IsValid(&why)) {
    throw std::invalid_argument("--lyapunov-cost-to-go: " + why);
  }
  m->R = s.common.R;
}

// The design constants of the exact Lyapunov check (eq. 16, eq. 18, eq. 21, eq. 22) computed at
// start-up, before anything connects: the ones lyapac verify computes for this scenario at T =
// the robot period (its own duration, not --duration-s: the critic bounds come from the
// scenario's closed loop).
void ComputeDesignConstantsAtStartUp(const scenarios::Scenario& at_period, const ur::UrModel& model,
                                     robot::RuntimeMonitor::Options* m,
                                     reports::RunUrSetup* setup) {
  controller::RunSpec cs = at_period;
  cs.model = model;  // the run's arm (e.g. read from the robot)
  const auto t_start = std::chrono::steady_clock::now();
  m->constants = verify::ComputeDesignConstants(cs, verify::ConstantsOptions());
  setup->constants_compute_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  setup->constants_source =
      "computed at start-up: verify::ComputeDesignConstants(scenario at T = 1/rate, default "
      "ConstantsOptions)";
  std::cerr << "design constants computed at start-up in " << setup->constants_compute_s << " s\n";
}

// --certificate: a holding certificate made for this controller's filter at T = 1/rate (model,
// frame, DH, tool, T, Q, speed limits, every filter constant; lyapunov::CheckCompatible names the
// first field that differs). Its region and radius go to the monitor; refusals are bad input.
void LoadCertificate(const std::string& path, const scenarios::Scenario& s, double T,
                     const controller::KinematicController& primary, robot::LoopOptions* lo,
                     reports::RunUrSetup* setup) {
  robot::RuntimeMonitor::Options* m = &lo->monitor;
  const controller::LyapunovFilter* filter = primary.lyapunov_filter();
  if (!filter) {
    throw std::invalid_argument("--certificate: controller '" + std::string(primary.name()) +
                                "' has no Lyapunov filter (expected ac-certified or a variant)");
  }
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("--certificate: cannot read '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  try {
    auto c = std::make_shared<lyapunov::Certificate>(
        lyapunov::CertificateFromJson(nlohmann::json::parse(text.str())));
    lyapunov::CheckCompatible(*c, s.model, T, s.common.Q, s.model.qd_max_rad_s,
                              filter->constants());
    m->region = std::make_shared<const lyapunov::CertifiedRegion>(*c);
    // The region's box names the joint when the start is outside it (the loop refuses it).
    lo->region_box_lo_rad = c->region.q_min_rad;
    lo->region_box_hi_rad = c->region.q_max_rad;
    m->filter_radius_m = c->radius_m;
    setup->certificate = std::move(c);
    setup->certificate_path = path;
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument("--certificate: '" + path + "' is not JSON: " + e.what());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("--certificate: '" + path + "': " + e.what());
  }
}

// --calibration-from-robot: the robot's KinematicsInfo (primary interface, nothing is sent)
// replaces the scenario's nominal DH table; refused when the robot's reported type differs
// from the scenario's model or the values are not finite or not within
// ur::kMaxCalibrationDeviationM of the nominal TCP (robot/preflight.h).
void UseRobotCalibration(const RunUrArgs& a, scenarios::Scenario* s, reports::RunUrSetup* setup) {
  const std::uint16_t port = Port(a.primary_port, "--primary-port");
  const ur::UrModel nominal = s->model;
  const robot::RobotCalibration rc = robot::ReadRobotCalibration(a.robot, port, nominal, 5.0);
  s->model = rc.model;
  setup->kinematics = reports::RobotKinematicsJson(rc, nominal);
  std::cerr << "calibration from the robot (" << a.robot << ":" << port
            << "): " << (rc.nominal ? "the nominal DH table (an uncalibrated arm)" : rc.hash)
            << ", TCP within " << rc.tcp_deviation_m << " m of the nominal model\n";
}

// Locks memory and asks for SCHED_FIFO unless --no-realtime; says on stderr what worked.
robot::RealtimeStatus SetUpRealtime(bool no_realtime) {
  robot::RealtimeStatus rt;
  if (!no_realtime) {
    rt = robot::ConfigureRealtime(/*lock_memory=*/true, /*priority=*/0);
  } else {
    rt.memory_detail = rt.sched_detail = "disabled by --no-realtime";
  }
  std::cerr << rt.Report();
  return rt;
}

// Runs the pre-flight checks (robot/preflight.h) before the first speedj: prints the report,
// throws CLI::RuntimeError(1) when a check fails; returns the summary as JSON for
// summary.json. A loopback robot without --dashboard-port skips the dashboard checks (its
// dashboard port cannot be guessed, and another simulator may own 29999).
nlohmann::json PreflightOrExit(const RunUrArgs& a, const scenarios::Scenario& s) {
  robot::Preflight::Options po;
  po.host = a.robot;
  po.rtde_port = Port(a.rtde_port, "--rtde-port");
  bool loopback = a.robot == "localhost" || a.robot.rfind("127.", 0) == 0;
  po.dashboard_port =
      a.dashboard_port >= 0 ? Port(a.dashboard_port, "--dashboard-port") : (loopback ? -1 : 29999);
  po.model = s.model.type;
  const robot::Preflight::Summary r = robot::Preflight(po).Run();
  std::cerr << r.BriefReport();
  nlohmann::json j = {
      {"passed", r.passed},
      {"failures", r.failures},
      {"warnings", r.warnings},
      {"software_version", std::to_string(r.version.major) + "." + std::to_string(r.version.minor) +
                               "." + std::to_string(r.version.bugfix)},
      {"robot_mode", r.robot_mode},
      {"safety_mode", r.safety_mode},
      {"robot_model", r.robot_model},
      {"remote_control", r.remote_control},
      {"target_speed_fraction", r.target_speed_fraction},
      {"speed_scaling", r.speed_scaling}};
  if (!r.passed) {
    std::cerr << "lyapac run-ur: pre-flight checks failed; nothing was sent to the robot\n";
    throw CLI::RuntimeError(1);
  }
  return j;
}

void RunUr(const RunUrArgs& a) {
  CheckRate(a.rate);
  if (a.robot.empty()) throw std::invalid_argument("--robot: expected a host name or address");
  const double T = 1.0 / a.rate;
  // Everything is validated before anything connects or is written.
  reports::RunUrSetup setup;
  const scenarios::Scenario at_period = ScenarioAtRobotPeriod(a, T, &setup.scenario_sample_time_s);
  scenarios::Scenario s = RobotScenario(a, at_period);
  if (a.calibration_from_robot) UseRobotCalibration(a, &s, &setup);
  std::cerr << "kinematics: " << ur::ToString(s.model.type) << ", calibration "
            << (a.calibration_from_robot
                    ? "from the robot"
                    : (s.model.calibration ? s.model.calibration->source : std::string("none")))
            << "\n";
  auto primary = controller::MakeController(s, s.controller);
  std::unique_ptr<controller::KinematicController> fallback = MakeFallback(a, s);
  const auto reference = controller::MakeTrajectory(s.reference);
  robot::LoopOptions lo = LoopOptionsFor(a, s);
  SetMonitorOptions(a, s, T, *primary, &lo.monitor, &setup);
  if (!a.certificate.empty()) LoadCertificate(a.certificate, s, T, *primary, &lo, &setup);
  // Design constants of the exact Lyapunov check: from --uub-from, else computed now for the
  // actor-critic.
  const bool is_ac = primary->learns();
  if (a.uub_from.empty() && is_ac && !a.no_design_constants) {
    ComputeDesignConstantsAtStartUp(at_period, s.model, &lo.monitor, &setup);
  }
  if (lo.monitor.constants && !is_ac) {
    setup.constants_source += " (not used: controller '" + s.controller + "' has no critic)";
  }
  if (fallback) setup.fallback_controller = std::string(fallback->name());
  robot::ControlLoop loop(s.model, *reference, primary.get(), fallback.get(), lo);

  // The run directory is staged now, so an unwritable --out fails before the arm moves.
  reports::RunDirectory dir(a.out);
  setup.realtime = SetUpRealtime(a.no_realtime);
  if (!a.no_preflight) setup.preflight = PreflightOrExit(a, s);
  InstallSignalHandlers();
  std::vector<controller::StepRecord> steps;
  std::vector<robot::CycleRecord> cycles;
  const robot::LoopSummary ls = loop.Run(&g_interrupted, &steps, &cycles);

  const controller::SimulationSummary sim_summary =
      reports::WriteRunUrDirectory(s, lo, setup, ls, steps, cycles, &dir);
  std::cout << reports::SummaryText(s, s.controller, sim_summary)
            << reports::KinematicsLine(setup.kinematics.is_null() ? reports::KinematicsJson(s.model)
                                                                  : setup.kinematics)
            << ls.BriefReport() << "  wrote " << a.out
            << "/{scenario.yaml,steps.csv,summary.json}\n";
  const int status = robot::ExitStatus(ls.end_reason);
  if (status != 0) {
    std::cerr << "lyapac run-ur: " << robot::ToString(ls.end_reason) << ": " << ls.message << "\n";
    throw CLI::RuntimeError(status);
  }
}

// "5.23.0" or "5.23.0.12345" -> a controller version; throws std::invalid_argument.
ur_io::rtde::ControllerVersion ParseSoftwareVersion(const std::string& s) {
  std::vector<std::uint32_t> parts;
  std::stringstream ss(s);
  std::string part;
  bool ok = !s.empty() && s.back() != '.';
  while (ok && std::getline(ss, part, '.')) {
    ok = !part.empty() && part.size() <= 9 && part.find_first_not_of("0123456789") == part.npos;
    if (ok) parts.push_back(static_cast<std::uint32_t>(std::stoul(part)));
  }
  if (!ok || parts.size() < 3 || parts.size() > 4) {
    throw std::invalid_argument("--software-version: expected MAJOR.MINOR.BUGFIX[.BUILD], got '" +
                                s + "'");
  }
  parts.resize(4, 0);
  return ur_io::rtde::ControllerVersion{parts[0], parts[1], parts[2], parts[3]};
}

void UrSim(const UrSimArgs& a) {
  ur_sim::UrSim::Options o;
  o.bind_address = a.bind;
  o.rtde_port = Port(a.rtde_port, "--rtde-port");
  o.script_port = Port(a.script_port, "--script-port");
  o.dashboard_port = Port(a.dashboard_port, "--dashboard-port");
  o.primary_port =
      Port(a.primary_port >= 0 ? a.primary_port : (a.rtde_port == 0 ? 0 : 30001), "--primary-port");
  if (!a.software_version.empty()) o.software_version = ParseSoftwareVersion(a.software_version);
  o.model = ur::ModelTypeFromString(a.model);
  o.rate_hz = a.rate > 0.0 ? a.rate : ur::ControllerRateHz(o.model);
  CheckRate(o.rate_hz);
  if (!a.q0.empty()) {
    if (a.q0.size() != 6) {
      throw std::invalid_argument("--q0: expected 6 joint angles [rad], got " +
                                  std::to_string(a.q0.size()));
    }
    for (int i = 0; i < 6; ++i) o.q0[i] = a.q0[i];
  }
  o.faults = ur_sim::ParseFaults(a.fault);
  o.max_runtime_s = a.max_runtime_s;
  o.unlock_delay_s = a.unlock_delay_s;
  o.realtime_priority = a.realtime_priority;
  if (a.remote_control != "on" && a.remote_control != "off") {
    throw std::invalid_argument("--remote-control: expected on or off, got '" + a.remote_control +
                                "'");
  }
  o.remote_control = a.remote_control == "on";
  o.speed_slider = a.speed_slider;
  o.lockstep = a.lockstep;
  o.actuator = ur::ActuatorPreset(a.actuator);  // throws naming the presets
  if (a.actuator_latency >= 0) o.actuator.latency_periods = a.actuator_latency;
  if (a.actuator_time_constant >= 0.0) o.actuator.time_constant_s = a.actuator_time_constant;
  o.actuator_seed = a.actuator_seed;
  if (!a.calibration.empty()) {
    o.calibration =
        std::make_shared<const ur::Calibration>(scenarios::LoadCalibrationFile(a.calibration));
  }
  o.log = &std::cout;
  ur_sim::UrSim sim(o);  // validates (throws std::invalid_argument naming the field)
  if (a.bind != "127.0.0.1" && a.bind.rfind("127.", 0) != 0) {
    std::cerr << "warning: ur-sim binds to " << a.bind << ", not loopback\n";
  }
  std::string why;
  if (!sim.Start(&why)) throw std::runtime_error(why);
  InstallSignalHandlers();
  while (sim.running() && !g_interrupted.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  sim.Stop();
  const ur_sim::SimStats st = sim.stats();
  std::cout << "t=end event ur-sim stopped: ticks " << st.ticks << ", packages sent "
            << st.packages_sent << ", lost " << st.packages_lost << ", late ticks caught up "
            << st.overrun_ticks << " (in " << st.late_wakeups << " late wake-ups)"
            << ", script lines " << st.script_lines << " (rejected " << st.script_rejected
            << "), protective stops " << st.protective_stops << std::endl;
}

// run-ur's options of the runtime monitor, the fallback and the exact Lyapunov check.
void AddRunUrMonitorOptions(CLI::App* run, RunUrArgs* ra) {
  run->add_option("--fallback", ra->fallback,
                  "Fallback when the monitor trips: a baseline (clik|dls|jt) or none")
      ->capture_default_str();
  run->add_option("--monitor", ra->monitor, "Runtime monitor action: fallback|stop|off")
      ->capture_default_str();
  run->add_option("--uub-radius-m", ra->uub_radius_m, "Monitor UUB radius [m]")
      ->capture_default_str();
  run->add_option("--uub-from", ra->uub_from,
                  "Design constants of a lyapac verify run (its JSON), computed at T = 1/rate: "
                  "the UUB radius r_e (eq. 22) and the exact dL_c check (eq. 16/18, 21, 22)");
  run->add_option("--monitor-increase-steps", ra->monitor_increase_steps,
                  "Consecutive failing cycles (Lyapunov increases outside the radius or set) "
                  "before a trip")
      ->capture_default_str();
  run->add_option("--monitor-trips", ra->monitor_trips,
                  "Checks that trip the monitor: lc-uub (exact dL_c >= 0 outside the UUB set, "
                  "eq. 22), lc-bound21 (dL_c above eq. 21), dv, growth, region (the certified "
                  "region); or none. Default: lc-uub,dv,growth; dv,region,growth for a "
                  "controller with a Lyapunov filter (ac-certified)");
  run->add_option("--certificate", ra->certificate,
                  "certificate.json of lyapac certify for this controller at T = 1/rate: refused "
                  "unless it holds and matches (model, T, Q, limits, filter constants); the "
                  "monitor then checks dV outside its radius and the certified region");
  run->add_option("--lyapunov-cost-to-go", ra->lyapunov_cost_to_go,
                  "Delta J of the exact check: critic (the critic's estimate along the measured "
                  "dq) or bellman (-psi, eq. 6)")
      ->capture_default_str();
  run->add_flag("--no-design-constants", ra->no_design_constants,
                "Without --uub-from, do not compute the design constants at start-up (the "
                "exact dL_c check is then off)");
}

void AddRunUrCommand(CLI::App& app) {
  auto ra = std::make_shared<RunUrArgs>();
  CLI::App* run = app.add_subcommand(
      "run-ur", "Run a scenario's controller on a UR arm (or ur-sim): RTDE state in, speedj out");
  run->add_option("scenario", ra->scenario, "Scenario YAML file")->required();
  run->add_option("--robot", ra->robot, "UR controller host name or address")->required();
  run->add_option("--rtde-port", ra->rtde_port, "RTDE port")->capture_default_str();
  run->add_option("--script-port", ra->script_port, "URScript port (secondary interface)")
      ->capture_default_str();
  run->add_option("--rate", ra->rate, "Robot rate: 125 (CB3) or 500 (e-Series) Hz; T = 1/rate")
      ->capture_default_str();
  run->add_option("--duration-s", ra->duration_s, "Duration [s] (overrides the scenario)");
  run->add_flag("--dry-run", ra->dry_run, "Compute and log commands, send none");
  run->add_option("--dashboard-port", ra->dashboard_port,
                  "Dashboard port for the pre-flight checks (default 29999; a loopback robot "
                  "without it skips the dashboard checks)");
  run->add_flag("--no-preflight", ra->no_preflight,
                "Skip the pre-flight checks (robot and safety mode, model, remote control, "
                "speed slider)");
  run->add_option("--out", ra->out, "Run directory to write")->required();
  run->add_option("--controller", ra->controller, "Controller (overrides the scenario)");
  AddRunUrMonitorOptions(run, ra.get());
  auto* wd_ms = run->add_option("--watchdog-ms", ra->watchdog_ms,
                                "Stop when no fresh state arrives for this long [ms] (a "
                                "sustained loss; shorter gaps are bridged by the last speedj)")
                    ->capture_default_str();
  run->add_option("--watchdog-periods", ra->watchdog_periods,
                  "The watchdog in robot periods instead of --watchdog-ms")
      ->check(CLI::PositiveNumber)
      ->excludes(wd_ms);
  run->add_option("--stale-packages", ra->stale_packages,
                  "Stop after this many consecutive packages whose timestamp did not advance")
      ->capture_default_str();
  run->add_option("--speedj-accel", ra->speedj_accel, "speedj acceleration [rad/s^2]")
      ->capture_default_str();
  run->add_option("--speedj-time-periods", ra->speedj_time_periods,
                  "speedj t in robot periods (the arm stops this long after the last command)")
      ->capture_default_str();
  run->add_option("--deadline-fraction", ra->deadline_fraction,
                  "A cycle is late when its latency exceeds this fraction of T")
      ->capture_default_str();
  run->add_flag("--simulated-clock", ra->simulated_clock,
                "The robot runs on a simulated clock (ur-sim --lockstep) and waits for every "
                "command: no command is late, and the loop does not date packages on the "
                "host's clock (LoopOptions::timing_check)");
  run->add_flag("--no-realtime", ra->no_realtime, "Do not lock memory or ask for SCHED_FIFO");
  run->add_option("--set", ra->overrides, "key.path=value scenario override (repeatable)");
  AddWeightsOption(run, &ra->overrides);
  run->add_option("--calibration", ra->calibration,
                  "Kinematics calibration YAML of the arm (as robot.calibration; not with a "
                  "scenario that sets it)");
  run->add_flag("--calibration-from-robot", ra->calibration_from_robot,
                "Read the arm's DH table (KinematicsInfo) over the primary interface before "
                "streaming; refused if the robot's type differs from the scenario's model");
  run->add_option("--primary-port", ra->primary_port,
                  "Primary interface port for --calibration-from-robot")
      ->capture_default_str();
  run->callback([ra] { RunUr(*ra); });
}

void AddUrSimCommand(CLI::App& app) {
  auto sa = std::make_shared<UrSimArgs>();
  CLI::App* sim = app.add_subcommand(
      "ur-sim", "Loopback simulator of the UR controller (RTDE, URScript port, dashboard)");
  sim->add_option("--bind", sa->bind, "Address to bind")->capture_default_str();
  sim->add_option("--rtde-port", sa->rtde_port, "RTDE port (0: pick a free one)")
      ->capture_default_str();
  sim->add_option("--script-port", sa->script_port, "URScript port")->capture_default_str();
  sim->add_option("--dashboard-port", sa->dashboard_port, "Dashboard port")->capture_default_str();
  sim->add_option(
      "--primary-port", sa->primary_port,
      "Primary client interface port (default 30001, or a free one with --rtde-port 0)");
  sim->add_option("--remote-control", sa->remote_control,
                  "on|off: e-Series remote control (off: script lines are not run)")
      ->capture_default_str();
  sim->add_option("--speed-slider", sa->speed_slider, "Initial speed slider fraction [0, 1]")
      ->capture_default_str();
  sim->add_option("--actuator", sa->actuator,
                  "ideal, ur-cb3, ur-e-series (ur/actuator.h): the latency, speed tracking, "
                  "noise and jitter the simulated arm applies to each speedj")
      ->capture_default_str();
  sim->add_option("--actuator-latency-periods", sa->actuator_latency,
                  "Override the preset's latency [periods] (an arm worse than assumed)");
  sim->add_option("--actuator-time-constant-s", sa->actuator_time_constant,
                  "Override the preset's speed tracking time constant [s]");
  sim->add_option("--actuator-seed", sa->actuator_seed, "Seed of the noise and the jitter")
      ->capture_default_str();
  sim->add_option("--software-version", sa->software_version,
                  "Reported controller version MAJOR.MINOR.BUGFIX[.BUILD] (default 3.15.7 at "
                  "125 Hz, 5.11.1 at 500 Hz); gates the RTDE fields");
  sim->add_option("--model", sa->model, ur::ModelNamesList())->capture_default_str();
  sim->add_option("--calibration", sa->calibration,
                  "Kinematics calibration YAML of the simulated arm (a DH chain): TCP outputs "
                  "from the calibrated FK, its DH table in the primary interface's "
                  "KinematicsInfo");
  sim->add_option("--rate", sa->rate, "125|500 Hz (default: 125 for CB3 arms, 500 for e-Series)");
  sim->add_option("--q0", sa->q0, "Initial joint angles [rad], 6 values")->delimiter(',');
  sim->add_option("--fault", sa->fault,
                  "Faults: KIND@TIME[:ARG],... e.g. disconnect@2s, stale@1s, delay@1s:20ms, "
                  "lose@1s:3, protective-stop@3s, program-stop@2s, slider@1s:0.5, "
                  "reduced@1s[:0.5] (times after the first RTDE START)");
  sim->add_option("--max-runtime-s", sa->max_runtime_s,
                  "Exit after this long (0: run until "
                  "Ctrl-C or dashboard shutdown)");
  sim->add_option("--unlock-delay-s", sa->unlock_delay_s,
                  "Dashboard refuses 'unlock protective stop' for this long")
      ->capture_default_str();
  sim->add_option("--realtime-priority", sa->realtime_priority,
                  "SCHED_FIFO priority of the simulator's tick thread (0: off; below run-ur's)")
      ->capture_default_str();
  sim->add_flag("--lockstep", sa->lockstep,
                "Simulated clock (tests): after START, tick when a script line answers the last "
                "package, not on the wall clock; robot time is unchanged");
  sim->callback([sa] { UrSim(*sa); });
}

}  // namespace

void RegisterUrCommands(CLI::App& app) {
  AddRunUrCommand(app);
  AddUrSimCommand(app);
}

}  // namespace lyapac::cli
