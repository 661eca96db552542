#include "reports/weights_report.h"

#include <cstdio>
#include <nlohmann/json.hpp>

#include "reports/provenance.h"
#include "scenarios/weights_file.h"

namespace lyapac::reports {

namespace {

nlohmann::json SettingsJson(const verify::TrainOptions& o) {
  return {{"horizon_s", o.horizon_s},
          {"data_end_s", o.data_end_s},
          {"label_horizon_s", o.label_horizon_s},
          {"perturbation_rad", o.perturbation_rad},
          {"perturbation_every_steps", o.perturbation_every_steps},
          {"perturbations_per_state", o.perturbations_per_state},
          {"label_steps", o.label_steps},
          {"ridge", o.ridge},
          {"gate_m", {o.gate_low_m, o.gate_high_m}},
          {"ground_truth",
           {{"backend", "riccati"},
            {"policy", "multi-start"},
            {"perturbed_starts", o.multi_start.perturbed_starts},
            {"perturbation_fraction", o.multi_start.perturbation_fraction},
            {"continuation", o.multi_start.continuation}}}};
}

nlohmann::json TrainingJson(const verify::TrainResult& r) {
  return {{"optimum_start", r.optimum_start},
          {"optimum_local_optima", r.optimum_local_optima},
          {"samples_optimum", r.samples_optimum},
          {"samples_perturbed", r.samples_perturbed},
          {"solves", r.solves},
          {"solves_failed", r.solves_failed},
          {"starts_outside_limits", r.starts_outside_limits},
          {"rms_target_rad_s", r.rms_target_rad_s},
          {"rms_residual_rad_s", r.rms_residual_rad_s},
          {"optimum_time_s", r.optimum_time_s},
          {"labels_time_s", r.labels_time_s},
          {"fit_time_s", r.fit_time_s},
          {"provenance", Provenance()}};
}

}  // namespace

std::string TrainedWeightsText(const scenarios::Scenario& s, const verify::TrainOptions& o,
                               verify::TrainResult* r) {
  controller::CorrectionProvenance& p = r->correction.provenance;
  p.scenario_name = s.name;
  p.scenario_hash = scenarios::Fnv1a64Hex(scenarios::ToYaml(s));
  p.git_revision = GitRevision();
  p.settings = SettingsJson(o).dump();
  return scenarios::WeightsToJson(r->correction, TrainingJson(*r).dump());
}

std::string TrainSummaryLine(const std::string& name, const verify::TrainResult& r) {
  char b[512];
  std::snprintf(b, sizeof b,
                "train %s: %d labels (%d from the optimum %.6f, %d from %d re-solves, %d failed); "
                "RMS of u* - prior %.4g rad/s, residual %.4g rad/s; %.1f s (optimum %.1f s, "
                "labels %.1f s, fit %.2f s); seed %llu",
                name.c_str(), r.samples_optimum + r.samples_perturbed, r.samples_optimum,
                r.correction.provenance.optimum_cost, r.samples_perturbed, r.solves,
                r.solves_failed, r.rms_target_rad_s, r.rms_residual_rad_s,
                r.optimum_time_s + r.labels_time_s + r.fit_time_s, r.optimum_time_s,
                r.labels_time_s, r.fit_time_s, static_cast<unsigned long long>(r.seed));
  return b;
}

}  // namespace lyapac::reports
