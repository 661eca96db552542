#include "reports/simulation_report.h"

#include <cstdio>
#include <sstream>

#include "controller/registry.h"
#include "reports/provenance.h"
#include "reports/run_directory.h"

namespace lyapac::reports {

std::string StepsCsvHeader() {
  std::string h = "t";
  for (int i = 1; i <= 6; ++i) h += ",q" + std::to_string(i);
  for (int i = 1; i <= 6; ++i) h += ",u" + std::to_string(i);
  for (const char* v : {"x", "x_d", "e"})
    for (const char* c : {"x", "y", "z"}) h += std::string(",") + v + "_" + c;
  h += ",e_norm,rms_error,actor_norm,critic_norm,psi,clamped,limited_joints,critic_flags,status,"
       "G_minus_Gd_norm,delta_ec_norm,filter_flags";
  return h;
}

std::string StepsCsvRow(const controller::StepRecord& r) {
  std::string s;
  s.reserve(512);
  char buf[40];
  auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, ",%.10g", v);
    s += buf;
  };
  std::snprintf(buf, sizeof buf, "%.6f", r.t);
  s += buf;
  for (int i = 0; i < 6; ++i) num(r.q[i]);
  for (int i = 0; i < 6; ++i) num(r.u[i]);
  for (int i = 0; i < 3; ++i) num(r.x[i]);
  for (int i = 0; i < 3; ++i) num(r.x_d[i]);
  for (int i = 0; i < 3; ++i) num(r.e[i]);
  num(r.e_norm);
  num(r.running_rms);
  num(r.actor_norm);
  num(r.critic_norm);
  num(r.psi);
  s += r.clamped ? ",1" : ",0";
  s += "," + std::to_string(r.limited_joints);
  s += "," + std::to_string(r.critic_flags);
  s += "," + std::string(controller::ToString(r.status));
  num(r.G_minus_Gd_norm);
  num(r.delta_ec_norm);
  s += "," + std::to_string(r.filter_flags);
  return s;
}

std::string StepsCsv(const std::vector<controller::StepRecord>& steps) {
  std::string out = StepsCsvHeader() + "\n";
  out.reserve(steps.size() * 400 + out.size());
  for (const auto& r : steps) {
    out += StepsCsvRow(r);
    out += '\n';
  }
  return out;
}

nlohmann::json SummaryJson(const scenarios::Scenario& scenario, const std::string& controller,
                           const controller::SimulationSummary& s) {
  nlohmann::json j;
  j["scenario"] = scenario.name;
  j["controller"] = controller;
  j["seed"] = scenario.seed;
  j["sample_time_s"] = scenario.common.sample_time_s;
  j["duration_s"] = s.duration_s;
  j["steps"] = s.steps;
  j["rms_error_m"] = s.rms_error_m;
  j["rms_window"] = "last 20% of the steps";
  j["final_error_m"] = s.final_error_m;
  j["time_to_1cm_s"] = s.time_to_1cm_s ? nlohmann::json(*s.time_to_1cm_s) : nlohmann::json();
  j["time_to_1cm_definition"] = "first time after which |e| < 1 cm until the end of the run";
  j["first_below_1cm_s"] =
      s.first_below_1cm_s ? nlohmann::json(*s.first_below_1cm_s) : nlohmann::json();
  j["max_abs_joint_speed_rad_s"] = std::vector<double>(s.max_abs_joint_speed_rad_s.data(),
                                                       s.max_abs_joint_speed_rad_s.data() + 6);
  j["joint_speed_limits_rad_s"] = std::vector<double>(scenario.model.qd_max_rad_s.data(),
                                                      scenario.model.qd_max_rad_s.data() + 6);
  j["speed_limit_mode"] = std::string(controller::ToString(scenario.common.speed_limit_mode));
  j["speed_limit_violations"] = s.speed_limit_violations;
  j["clamped_steps"] = s.clamped_steps;
  j["raw_limit_exceedances"] = s.raw_limit_exceedances;
  j["accumulated_cost"] = s.accumulated_cost;
  j["accumulated_cost_definition"] = "sum over steps of psi(k) = 1/2 (e'Qe + u_e'R u_e), eq. 5";
  j["error_steps"] = s.error_steps;
  j["joint_limit_violations"] = s.joint_limit_violations;
  j["critic_degenerate_steps"] = s.critic_degenerate_steps;
  j["max_G_minus_Gd_norm_m"] = s.max_G_minus_Gd_norm;
  j["filter_active_steps"] = s.filter_active_steps;
  j["filter_constraint_steps"] = s.filter_constraint_steps;
  j["filter_infeasible_steps"] = s.filter_infeasible_steps;
  j["feedforward"] = std::string(controller::ToString(scenario.feedforward));
  j["git_revision"] = GitRevision();
  j["provenance"] = Provenance();
  return j;
}

std::string SummaryText(const scenarios::Scenario& scenario, const std::string& controller,
                        const controller::SimulationSummary& s) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(4);
  os << "scenario " << scenario.name << "  controller " << controller << "  seed " << scenario.seed
     << "  T " << scenario.common.sample_time_s * 1e3 << " ms  steps " << s.steps << "\n";
  os << "  rms error (last 20%)  " << s.rms_error_m * 1e3 << " mm\n";
  os << "  final error           " << s.final_error_m * 1e3 << " mm\n";
  os << "  time to 1 cm (stays)  ";
  if (s.time_to_1cm_s)
    os << *s.time_to_1cm_s << " s\n";
  else
    os << "never\n";
  os << "  peak joint speeds     ";
  for (int i = 0; i < 6; ++i) os << s.max_abs_joint_speed_rad_s[i] << (i < 5 ? " " : " rad/s\n");
  os << "  clamped steps         " << s.clamped_steps
     << "  (limit violations sent: " << s.speed_limit_violations << ")\n";
  os << "  accumulated cost      " << s.accumulated_cost << "\n";
  if (s.error_steps) os << "  ERROR steps           " << s.error_steps << "\n";
  os << "  git " << GitRevision() << "\n";
  return os.str();
}

controller::SimulationResult SimulateScenario(const scenarios::Scenario& s) {
  auto ctl = controller::MakeController(s, s.controller);
  const auto ref = controller::MakeTrajectory(s.reference);
  return controller::Simulate(*ref, ctl.get(), s.simulation());
}

std::string WriteSimulationRun(const std::string& out_dir, const scenarios::Scenario& s,
                               const controller::SimulationResult& result) {
  RunDirectory dir(out_dir);
  dir.Write("scenario.yaml", scenarios::ToYaml(s));
  dir.Write("steps.csv", StepsCsv(result.steps));
  dir.Write("summary.json", SummaryJson(s, s.controller, result.summary).dump(2) + "\n");
  dir.Commit();
  return SummaryText(s, s.controller, result.summary) + "  wrote " + out_dir +
         "/{scenario.yaml,steps.csv,summary.json}\n";
}

}  // namespace lyapac::reports
