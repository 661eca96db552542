#include "verify/checks.h"

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

namespace lyapac::verify {

namespace {

// ---- Stages ----

void RunCertifiedDecreaseStage(const controller::RunSpec& sc, const VerifyRunConfig& cfg,
                               VerifyOutcome* out) {
  // Not applicable to a controller without a Lyapunov filter (the paper's).
  if (!HasLyapunovFilter(cfg.scenario_controller)) return;
  CertifiedDecreaseOptions o;
  o.controller = cfg.scenario_controller;
  o.region = cfg.certificate_region;
  o.samples = cfg.samples;
  o.seed = cfg.seed;
  o.threads = 2;  // results do not depend on it
  out->certified_decrease = RunCertifiedDecrease(sc, o);
}

// A stage's summary as its verify.json block, null when the stage did not run.
template <typename Summary>
nlohmann::json JsonOrNull(const std::optional<Summary>& summary) {
  return summary ? ToJson(*summary) : nlohmann::json();
}

void RunTrajectoryStage(const controller::RunSpec& sc, const VerifyRunConfig& cfg,
                        VerifyOutcome* out) {
  TrajectoryCheckOptions to;
  to.controller = cfg.lyapunov.controller;
  to.duration_s = cfg.trajectory_duration_s;
  to.lyapunov = cfg.lyapunov;
  to.ground_truth_stride = cfg.trajectory_ground_truth_stride;
  out->trajectory = RunTrajectoryCheck(sc, out->constants, to);
}

void RunFalsificationStage(const controller::RunSpec& sc, const VerifyRunConfig& cfg,
                           VerifyOutcome* out) {
  if (out->records.empty()) return;
  const SweepOptions sweep = cfg.MakeSweepOptions(1, 0, 1);
  FalsifyOptions fo = cfg.falsify;
  fo.seed = cfg.seed;
  out->falsification = Falsify(sc, out->constants, sweep, out->records, fo);
  out->counterexample_files.clear();
  out->counterexample_json.clear();
  int n = 0;
  for (const Counterexample& c : out->falsification->best) {
    ++n;
    std::string name =
        "counterexamples/" + std::string(ToString(c.objective)) + "_" + std::to_string(n) + ".json";
    out->counterexample_files.push_back(name);
    out->counterexample_json.push_back(
        CounterexampleJson(c, cfg.scenario_path, cfg.overrides, out->constants, cfg.lyapunov));
  }
}

nlohmann::json FalsificationStageJson(const VerifyOutcome& o) {
  if (!o.falsification) return nlohmann::json();
  nlohmann::json f = nlohmann::json::array();
  for (size_t i = 0; i < o.falsification->best.size(); ++i) {
    const auto& ce = o.falsification->best[i];
    f.push_back({{"objective", std::string(ToString(ce.objective))},
                 {"method", ce.method},
                 {"value", ce.value},
                 {"violates", ce.violates},
                 {"dL", ce.result.dL},
                 {"bound21", ce.result.bound21},
                 {"e_norm_m", ce.result.e_norm},
                 {"evaluations", ce.evaluations},
                 {"file", o.counterexample_files.at(i)}});
  }
  return {{"results", f}, {"evaluations", o.falsification->evaluations}};
}

void RunDiscretizationStage(const controller::RunSpec& sc, const VerifyRunConfig& cfg,
                            VerifyOutcome* out) {
  const SweepOptions sweep = cfg.MakeSweepOptions(1, 0, 1);
  DiscretizationOptions dopt;
  dopt.states = cfg.discretization_states;
  dopt.sampling = sweep.sampling;
  dopt.lyapunov = cfg.lyapunov;
  out->discretization = RunDiscretizationCheck(sc, out->constants, dopt);
}

}  // namespace

const std::vector<CheckStage>& CheckStages() {
  static const std::vector<CheckStage> kStages = {
      {"trajectory", "--no-trajectory", "Skip the trajectory check", "run_trajectory",
       &RunTrajectoryStage, [](const VerifyOutcome& o) { return JsonOrNull(o.trajectory); }},
      {"falsification", "--no-falsify", "Skip falsification", "run_falsification",
       &RunFalsificationStage, &FalsificationStageJson},
      {"discretization", "--no-discretization", "Skip the CVODE discretisation check",
       "run_discretization", &RunDiscretizationStage,
       [](const VerifyOutcome& o) { return JsonOrNull(o.discretization); }},
      {"certified_decrease", "--no-certified-decrease",
       "Skip the true-plant Delta V check of ac-certified", "run_certified_decrease",
       &RunCertifiedDecreaseStage,
       [](const VerifyOutcome& o) { return JsonOrNull(o.certified_decrease); }},
  };
  return kStages;
}

const CheckStage* FindCheckStage(std::string_view name) {
  for (const CheckStage& s : CheckStages()) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

}  // namespace lyapac::verify
