#include "reports/run_ur_report.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include "lyapunov/constants.h"
#include "lyapunov/online_lyapunov.h"
#include "reports/simulation_report.h"
#include "robot/monitor.h"
#include "ur/calibration.h"

namespace lyapac::reports {

namespace {

std::string VersionString(const ur_io::rtde::ControllerVersion& v) {
  return std::to_string(v.major) + "." + std::to_string(v.minor) + "." + std::to_string(v.bugfix) +
         "." + std::to_string(v.build);
}

// The exact Lyapunov check (eq. 16, eq. 18, eq. 21, eq. 22): where its constants came from,
// the constants, and its counters over the run.
nlohmann::json LyapunovJson(const robot::LoopOptions& options, const RunUrSetup& setup,
                            const robot::LoopSummary& loop) {
  nlohmann::json lyap = {
      {"enabled", loop.lyapunov_check},
      {"constants_source", setup.constants_source},
      {"cost_to_go", std::string(lyapunov::ToString(options.monitor.lyapunov.cost_to_go))}};
  if (options.monitor.constants) {
    const lyapunov::DesignConstants& c = *options.monitor.constants;
    lyap["constants_compute_s"] = setup.constants_compute_s;
    lyap.update(lyapunov::ToJson(c));  // +inf r_e (Γ ≤ Γ_min) is written as null
  }
  if (loop.lyapunov_check) {
    const lyapunov::OnlineLyapunovCounts& n = loop.lyapunov_counts;
    lyap["cycles_fed"] = n.cycles;
    lyap["cycles_evaluated"] = n.evaluated;
    lyap["gaps"] = n.gaps;
    lyap["dL_nonnegative"] = n.not_decreasing;
    lyap["outside_uub"] = n.outside_uub;
    lyap["dL_nonnegative_outside_uub"] = n.not_decreasing_outside_uub;
    lyap["bound21_violated"] = n.bound21_violated;
    lyap["worst_margin"] = n.evaluated ? nlohmann::json(n.worst_margin) : nlohmann::json();
    lyap["worst_margin_step"] = n.worst_margin_step;
    lyap["max_dL"] = n.evaluated ? nlohmann::json(n.max_dL) : nlohmann::json();
  }
  return lyap;
}

// The Lyapunov filter's checks (a primary controller with a filter): the radius of the ΔV
// check and its source, and the ΔV and region counters over the run.
nlohmann::json FilterCheckJson(const RunUrSetup& setup, const robot::LoopSummary& loop) {
  if (!loop.filter_check) return {{"enabled", false}};
  const robot::RuntimeMonitor::FilterCounts& n = loop.filter_counts;
  nlohmann::json f = {
      {"enabled", true},
      {"claim",
       "V(e(k+1)) <= b(y)^2/2, b = max(sqrt(1 - alpha) y, y - decrease_step, b_f), for the true "
       "plant: dV < 0 outside "
       "|e| >= r, on the certified region"},
      {"radius_m", loop.filter_radius_m},
      {"radius_source", setup.certificate ? "certificate radius_m" : "filter ball_radius_m"},
      {"cycles", n.cycles},
      {"dv_evaluated", n.dv_evaluated},
      {"dv_outside_radius", n.dv_outside_radius},
      {"dv_nonnegative_outside_radius", n.dv_nonnegative_outside},
      {"max_dv_outside_radius",
       n.dv_outside_radius ? nlohmann::json(n.max_dv_outside) : nlohmann::json()}};
  nlohmann::json r = {{"enabled", loop.region_check}};
  if (loop.region_check) {
    r["cycles_checked"] = n.region_checked;
    r["cycles_outside"] = n.outside_region;
    r["outside_joint_box"] = n.outside_joint_box;
    r["unproved_leaf"] = n.unproved_leaf;
    r["error_above_E"] = n.error_above_max;
    r["reference_step_above_G_max"] = n.reference_step_above_max;
    r["first_outside_step"] = n.first_outside_step;
    r["first_outside"] = n.first_outside_step >= 0
                             ? nlohmann::json(std::string(lyapunov::ToString(n.first_outside)))
                             : nlohmann::json();
  }
  f["region"] = r;
  f["actuator"] = {
      {"assumption",
       "q(k+1) - q(k) - T u(k) within W per joint (the certificate's residual bound), speeds "
       "unscaled, a decreasing command within the rate box u(k-1) +- a_c T"},
      {"residual_bound_rad", loop.residual_bound_rad},
      {"steps_checked", n.residual_checked},
      {"steps_outside", n.residual_outside},
      {"max_residual_rad", n.max_residual_rad},
      {"speed_scaled_cycles", n.speed_scaled},
      {"filter_infeasible_cycles", n.infeasible},
      {"filter_infeasible_before_start", n.infeasible_before_start},
      {"proof_start_step", n.proof_start_step},
      {"first_outside_step", n.first_actuator_step}};
  f["timing"] = {
      {"assumption",
       "one command per robot period, acting from the tick after its package (d periods later "
       "behind a latency): cycles the loop marks off that schedule (a command older than the "
       "deadline, a restart from rest after a gap of speedj's t) are not differenced"},
      {"checked", loop.timing_check},
      {"off_schedule_commands", loop.off_schedule_commands},
      {"command_age_max_ms", loop.command_age_max_ms},
      {"restarts", loop.restarts},
      {"first_restart_step", loop.first_restart_step},
      {"off_schedule_cycles", n.off_schedule},
      {"first_off_schedule_step", n.first_off_schedule_step}};
  return f;
}

// The certificate given with --certificate: what it states, over which region; null without.
nlohmann::json CertificateJson(const RunUrSetup& setup) {
  if (!setup.certificate) return nullptr;
  const lyapunov::Certificate& c = *setup.certificate;
  const lyapunov::CertificateRegionData& g = c.region;
  long long proved = 0;
  for (char ch : c.joint_leaves.status) proved += ch == 'p' ? 1 : 0;
  auto vec = [](const Vector6d& v) { return std::vector<double>(v.data(), v.data() + 6); };
  return {{"path", setup.certificate_path},
          {"holds", c.holds},
          {"compatible", true},
          {"radius_m", c.radius_m},
          {"alpha", c.filter.alpha},
          {"sample_time_s", c.filter.sample_time_s},
          {"statement", c.statement},
          {"git_revision", c.git_revision},
          {"region",
           {{"q_min_rad", vec(g.q_min_rad)},
            {"q_max_rad", vec(g.q_max_rad)},
            {"branched_joints", c.branched_joints},
            {"sigma_min_m", g.sigma_min_m},
            {"error_max_m", g.error_max_m},
            {"G_max_m", std::isfinite(g.G_max_m) ? nlohmann::json(g.G_max_m) : nlohmann::json()},
            {"joint_leaves", c.joint_leaves.path.size()},
            {"joint_leaves_proved", proved}}}};
}

// The runtime monitor: its checks and settings, the fallback, and the exact check.
nlohmann::json MonitorJson(const robot::LoopOptions& options, const RunUrSetup& setup,
                           const robot::LoopSummary& loop) {
  nlohmann::json m = {
      {"action", std::string(robot::ToString(options.monitor.action))},
      {"checks",
       "exact Lyapunov difference dL_c (eq. 16/18) against the UUB set (eq. 22) and "
       "bound (eq. 21) while the actor-critic runs (with design constants); one-step "
       "Lyapunov difference of V(e) = e'Qe/2 outside the UUB radius; |e| <= growth * "
       "max(|e(0)|, radius); plant residual (logged)"},
      {"trips", robot::MonitorTripsToString(options.monitor)},
      {"uub_radius_m", options.monitor.uub_radius_m},
      {"uub_radius_source", setup.uub_radius_source},
      {"max_increase_steps", options.monitor.max_increase_steps},
      {"flagged_cycles", loop.monitor_flagged_cycles},
      {"fallback_controller", setup.fallback_controller},
      {"fallback_engaged", loop.fallback_engaged},
      {"fallback_step", loop.fallback_step},
      {"fallback_reason", loop.fallback_reason},
      {"fallback_trip_flags",
       robot::MonitorFlagNames(loop.fallback_flags & robot::kMonitorTripMask)},
      {"active_controller_at_end", loop.active_controller}};
  m["lyapunov"] = LyapunovJson(options, setup, loop);
  m["filter"] = FilterCheckJson(setup, loop);
  return m;
}

nlohmann::json RealtimeJson(const robot::RealtimeStatus& rt) {
  return {{"memory_locked", rt.memory_locked}, {"memory_detail", rt.memory_detail},
          {"sched_fifo", rt.sched_fifo},       {"priority", rt.priority},
          {"sched_detail", rt.sched_detail},   {"preempt_rt_kernel", rt.preempt_rt_kernel}};
}

}  // namespace

std::string UrStepsCsv(const std::vector<controller::StepRecord>& steps,
                       const std::vector<robot::CycleRecord>& cycles) {
  std::string out =
      StepsCsvHeader() +
      ",robot_time_s,latency_ms,period_ms,late,skipped_packages,monitor_flags,"
      "lyapunov_delta,residual_m,fallback_active,guard_clamped,sent,lc_delta,lc_bound21,"
      "lc_flags,command_age_ms,off_schedule,braking\n";
  char buf[512];
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const robot::CycleRecord& c = cycles[i];
    out += StepsCsvRow(steps[i]);
    std::snprintf(buf, sizeof buf,
                  ",%.6f,%.4f,%.4f,%d,%d,%u,%.10g,%.10g,%d,%d,%d,%.10g,%.10g,%u,%.4f,%d,%d\n",
                  c.robot_time_s, c.latency_ms, c.period_ms, c.late ? 1 : 0, c.skipped_packages,
                  c.monitor_flags, c.lyapunov_delta, c.residual_m, c.fallback_active ? 1 : 0,
                  c.guard_clamped ? 1 : 0, c.sent ? 1 : 0, c.lc_delta, c.lc_bound21, c.lc_flags,
                  c.command_age_ms, c.off_schedule ? 1 : 0, c.braking ? 1 : 0);
    out += buf;
  }
  return out;
}

std::string ValuesHash(const std::vector<double>& values) {
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a 64 offset basis
  for (double v : values) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    for (int b = 0; b < 8; ++b) {
      h ^= (bits >> (8 * b)) & 0xffu;
      h *= 1099511628211ull;  // FNV prime
    }
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

nlohmann::json KinematicsJson(const ur::UrModel& model) {
  nlohmann::json j = {{"model", std::string(ur::ToString(model.type))},
                      {"frame", std::string(ur::ToString(model.frame))}};
  if (!model.calibration) {
    j["calibration"] = {{"source", "none"}};
    return j;
  }
  const ur::Calibration& c = *model.calibration;
  std::vector<double> values;
  nlohmann::json joints = nlohmann::json::object();
  for (int i = 0; i < kNumJoints; ++i) {
    const ur::JointOrigin& o = c.joints[i];
    joints[std::string(ur::CalibrationJointNames()[i])] = {
        {"x", o.xyz_m[0]},      {"y", o.xyz_m[1]},       {"z", o.xyz_m[2]},
        {"roll", o.rpy_rad[0]}, {"pitch", o.rpy_rad[1]}, {"yaw", o.rpy_rad[2]}};
    for (int k = 0; k < 3; ++k) values.push_back(o.xyz_m[k]);
    for (int k = 0; k < 3; ++k) values.push_back(o.rpy_rad[k]);
  }
  ur::UrModel nominal = model;
  nominal.calibration.reset();
  j["calibration"] = {{"source", "file"},
                      {"path", c.source},
                      {"hash", c.hash},
                      {"values_hash", ValuesHash(values)},
                      {"tcp_deviation_m", ur::CalibrationDeviation(nominal, model)},
                      {"joints", joints}};
  return j;
}

nlohmann::json RobotKinematicsJson(const robot::RobotCalibration& c, const ur::UrModel& nominal) {
  const ur_io::primary::KinematicsInfo& k = c.kinematics;
  std::vector<double> values;
  nlohmann::json dh, deltas;
  struct Table {
    const char* name;
    const std::array<double, 6>* values;
    double ur::DhJoint::*nominal;
  };
  const std::array<Table, 4> tables{{{"theta", &k.dh_theta, &ur::DhJoint::theta_offset_rad},
                                     {"a", &k.dh_a, &ur::DhJoint::a_m},
                                     {"d", &k.dh_d, &ur::DhJoint::d_m},
                                     {"alpha", &k.dh_alpha, &ur::DhJoint::alpha_rad}}};
  for (const Table& t : tables) {
    dh[t.name] = *t.values;
    std::array<double, 6> d{};
    for (int i = 0; i < 6; ++i) d[i] = (*t.values)[i] - nominal.dh[i].*t.nominal;
    deltas[t.name] = d;
  }
  for (int i = 0; i < 6; ++i) {
    for (const Table& t : tables) values.push_back((*t.values)[i]);
  }
  const ur_io::primary::VersionMessage& v = c.version;
  nlohmann::json j = {{"model", std::string(ur::ToString(c.model.type))},
                      {"frame", std::string(ur::ToString(c.model.frame))}};
  j["calibration"] = {{"source", "robot"},
                      {"nominal", c.nominal},
                      {"hash", c.hash},
                      {"values_hash", ValuesHash(values)},
                      {"checksum", k.checksum},
                      {"calibration_status", k.calibration_status},
                      {"tcp_deviation_m", c.tcp_deviation_m},
                      {"dh", dh},
                      {"dh_deltas", deltas},
                      {"software_version", std::to_string(v.major) + "." + std::to_string(v.minor) +
                                               "." + std::to_string(v.bugfix)}};
  return j;
}

std::string KinematicsLine(const nlohmann::json& k) {
  const nlohmann::json& c = k.at("calibration");
  const std::string source = c.at("source").get<std::string>();
  std::string line = "  kinematics  " + k.at("model").get<std::string>() + ", calibration ";
  if (source == "none") return line + "none (nominal DH table)\n";
  char mm[64];
  std::snprintf(mm, sizeof mm, ", TCP within %.3f mm of nominal",
                1e3 * c.at("tcp_deviation_m").get<double>());
  if (source == "file") {
    return line + "from " + c.at("path").get<std::string>() + " (" +
           c.at("hash").get<std::string>() + ")" + mm + "\n";
  }
  return line + "from the robot (" +
         (c.at("nominal").get<bool>() ? std::string("its nominal table")
                                      : c.at("hash").get<std::string>()) +
         ")" + mm + "\n";
}

nlohmann::json RunUrSummaryJson(const scenarios::Scenario& scenario,
                                const controller::SimulationSummary& summary,
                                const robot::LoopOptions& options, const RunUrSetup& setup,
                                const robot::LoopSummary& loop) {
  const double T = 1.0 / options.rate_hz;
  nlohmann::json j = SummaryJson(scenario, scenario.controller, summary);
  j["sample_time_s"] = T;
  j["sample_time_source"] = "robot period at " + std::to_string(static_cast<int>(options.rate_hz)) +
                            " Hz (run-ur overrides the scenario's sample_time_s)";
  j["scenario_sample_time_s"] = setup.scenario_sample_time_s;
  j["rate_hz"] = options.rate_hz;
  j["dry_run"] = options.dry_run;
  j["end_reason"] = std::string(robot::ToString(loop.end_reason));
  j["end_message"] = loop.message;
  j["exit_status"] = robot::ExitStatus(loop.end_reason);
  j["cycles"] = loop.cycles;
  j["commands_sent"] = loop.commands_sent;
  j["latency_p50_ms"] = loop.latency_p50_ms;
  j["latency_p99_ms"] = loop.latency_p99_ms;
  j["latency_max_ms"] = loop.latency_max_ms;
  j["latency_definition"] = "data package received -> speedj written to the socket";
  j["late_cycles"] = loop.late_cycles;
  j["late_deadline_ms"] = options.deadline_fraction * T * 1e3;
  j["start"] = {{"offset", loop.start_offset},
                {"max_offset_rad", loop.start_max_offset_rad},
                {"tolerance_rad", options.start_tolerance_rad},
                {"definition",
                 "the first state's offset from the scenario's q0, per joint "
                 "beyond the tolerance (\"\": the run started at q0)"}};
  j["period_max_ms"] = loop.period_max_ms;
  // The stall that ended the run on the watchdog (not in period_max_ms: no cycle ran after it).
  j["watchdog_gap"] =
      loop.watchdog_gap_after_step < 0
          ? nlohmann::json(nullptr)
          : nlohmann::json{{"gap_ms", loop.watchdog_gap_ms},
                           {"after_step", loop.watchdog_gap_after_step},
                           {"after_s", loop.watchdog_gap_after_s},
                           {"definition",
                            "no fresh state from the last step's package to the watchdog's stop; "
                            "period_max_ms and late_cycles count only cycles that ran"}};
  j["skipped_packages"] = loop.skipped_packages;
  j["bridged_cycles"] = loop.bridged_cycles;
  j["missed_periods"] = loop.missed_periods;
  j["stale_packages"] = loop.stale_packages;
  j["guard_clamps"] = loop.guard_clamps;
  j["faults"] = loop.faults;
  j["stop_sent"] = loop.stop_sent;
  j["stop_detail"] = loop.stop_detail;
  j["robot_messages"] = loop.robot_messages;
  j["robot"] = {{"host", options.host},
                {"rtde_port", options.rtde_port},
                {"script_port", options.script_port},
                {"rtde_protocol", loop.protocol},
                {"controller_version", VersionString(loop.controller_version)}};
  j["speedj"] = {{"acceleration_rad_s2", options.speedj_accel_rad_s2},
                 {"time_s", options.speedj_time_periods * T},
                 {"stop_acceleration_rad_s2", options.stop_accel_rad_s2}};
  j["watchdog_ms"] = options.watchdog_ms;
  j["watchdog_periods"] = options.watchdog_ms * 1e-3 / T;
  j["stale_packages_limit"] = options.stale_packages_limit;
  j["monitor"] = MonitorJson(options, setup, loop);
  j["certificate"] = CertificateJson(setup);
  j["realtime"] = RealtimeJson(setup.realtime);
  j["preflight"] =
      setup.preflight.is_null() ? nlohmann::json("skipped (--no-preflight)") : setup.preflight;
  j["kinematics"] = setup.kinematics.is_null() ? KinematicsJson(scenario.model) : setup.kinematics;
  return j;
}

controller::SimulationSummary WriteRunUrDirectory(
    const scenarios::Scenario& scenario, const robot::LoopOptions& options, const RunUrSetup& setup,
    const robot::LoopSummary& loop, const std::vector<controller::StepRecord>& steps,
    const std::vector<robot::CycleRecord>& cycles, RunDirectory* dir) {
  const controller::SimulationSummary summary =
      controller::Summarize(steps, scenario.model, 1.0 / options.rate_hz);
  const nlohmann::json j = RunUrSummaryJson(scenario, summary, options, setup, loop);
  dir->Write("scenario.yaml", scenarios::ToYaml(scenario));
  dir->Write("steps.csv", UrStepsCsv(steps, cycles));
  dir->Write("summary.json", j.dump(2) + "\n");
  dir->Commit();
  return summary;
}

}  // namespace lyapac::reports
