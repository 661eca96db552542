#include "verify/run.h"

#include <chrono>
#include <stdexcept>

#include "verify/checks.h"
#include "verify/claims.h"

namespace lyapac::verify {

void VerifyRunConfig::Validate() const {
  std::string why;
  if (samplers.empty()) throw std::invalid_argument("sampler: expected at least one sampler");
  const auto k = static_cast<std::int64_t>(samplers.size());
  if (samples < 0 || samples % k != 0) {
    throw std::invalid_argument("samples: expected a non-negative multiple of " +
                                std::to_string(k) + " (one share per sampler), got " +
                                std::to_string(samples));
  }
  if (!sampling.IsValid(&why) || !lyapunov.IsValid(&why) || !constants.IsValid(&why) ||
      !falsify.IsValid(&why)) {
    throw std::invalid_argument(why);
  }
  if (trajectory_ground_truth_stride < 1) {
    throw std::invalid_argument("trajectory_ground_truth_stride: expected >= 1, got " +
                                std::to_string(trajectory_ground_truth_stride));
  }
  for (const std::string& name : skipped_stages) {
    if (!FindCheckStage(name)) {
      throw std::invalid_argument("skipped_stages: expected a stage of verify/checks.h, got '" +
                                  name + "'");
    }
  }
  if (constants.controller != lyapunov.controller) {
    throw std::invalid_argument(
        "controller: the design constants and the sweep must analyse one "
        "controller, got '" +
        constants.controller + "' and '" + lyapunov.controller + "'");
  }
  if (discretization_states < 1) {
    throw std::invalid_argument("discretization_states: expected >= 1, got " +
                                std::to_string(discretization_states));
  }
}

SweepOptions VerifyRunConfig::MakeSweepOptions(int threads, int shard_index,
                                               int shard_count) const {
  SweepOptions o;
  o.samples_per_sampler = samples / static_cast<std::int64_t>(samplers.size());
  o.samplers = samplers;
  o.sampling = sampling;
  o.sampling.seed = seed;
  o.lyapunov = lyapunov;
  o.threads = threads;
  o.shard_index = shard_index;
  o.shard_count = shard_count;
  return o;
}

nlohmann::json VerifyRunConfig::ToJson() const {
  std::vector<std::string> names;
  for (SamplerKind s : samplers) names.emplace_back(verify::ToString(s));
  nlohmann::json j = {
      {"scenario_path", scenario_path},
      {"overrides", overrides},
      {"seed", seed},
      {"samples", samples},
      {"samplers", names},
      {"error_radius_m", sampling.error_radius_m},
      {"weight_half_width", sampling.weight_half_width},
      {"t_ref_max_s", sampling.t_ref_max_s},
      {"cost_to_go", std::string(lyapunov::ToString(lyapunov.cost_to_go))},
      {"horizon_steps", lyapunov.horizon_steps},
      {"ground_truth_tol", lyapunov.ground_truth_tol},
      {"ground_truth_spot_check_fraction", lyapunov.ground_truth_spot_check_fraction},
      {"ground_truth_starts", lyapunov.ground_truth_starts},
      {"trajectory_ground_truth_stride", trajectory_ground_truth_stride},
      {"jacobian_samples", constants.jacobian_samples},
      {"refine_starts", constants.refine_starts},
      {"refine_max_evaluations", constants.refine_max_evaluations},
      {"gamma", constants.gamma},
      {"gamma_factor", constants.gamma_factor},
      {"critic_bound_method", std::string(verify::ToString(constants.critic_bound_method))},
      {"phi_cM", constants.phi_cM},
      {"eps_cM", constants.eps_cM},
      {"fit_duration_s", constants.fit_duration_s},
      {"falsify_starts", falsify.starts},
      {"falsify_local_max_evaluations", falsify.local_max_evaluations},
      {"falsify_global_max_evaluations", falsify.global_max_evaluations},
      {"trajectory_duration_s", trajectory_duration_s},
      {"discretization_states", discretization_states}};
  // Recorded when it is not the paper's controller (configs before it was an option had none).
  if (lyapunov.controller != "ac") j["controller"] = lyapunov.controller;
  for (const CheckStage& stage : CheckStages())
    j[std::string(stage.config_key)] = RunsStage(stage.name);
  return j;
}

VerifyRunConfig VerifyRunConfig::FromJson(const nlohmann::json& j) {
  try {
    VerifyRunConfig c;
    c.scenario_path = j.at("scenario_path").get<std::string>();
    c.overrides = j.at("overrides").get<std::vector<std::string>>();
    c.seed = j.at("seed").get<std::uint64_t>();
    c.samples = j.at("samples").get<std::int64_t>();
    c.samplers.clear();
    for (const auto& s : j.at("samplers"))
      c.samplers.push_back(SamplerKindFromString(s.get<std::string>()));
    c.sampling.error_radius_m = j.at("error_radius_m");
    c.sampling.weight_half_width = j.at("weight_half_width");
    c.sampling.t_ref_max_s = j.at("t_ref_max_s");
    c.lyapunov.cost_to_go = lyapunov::CostToGoFromString(j.at("cost_to_go").get<std::string>());
    c.lyapunov.horizon_steps = j.at("horizon_steps");
    // Keys added with the ground_truth estimate: absent in the configs of earlier runs.
    c.lyapunov.ground_truth_tol = j.value("ground_truth_tol", c.lyapunov.ground_truth_tol);
    // Absent before the Ipopt spot checks: those runs checked none.
    c.lyapunov.ground_truth_spot_check_fraction = j.value("ground_truth_spot_check_fraction", 0.0);
    // Absent before the multi-start policy: those runs solved from one start.
    c.lyapunov.ground_truth_starts = j.value("ground_truth_starts", 1);
    c.trajectory_ground_truth_stride =
        j.value("trajectory_ground_truth_stride", c.trajectory_ground_truth_stride);
    c.constants.jacobian_samples = j.at("jacobian_samples");
    c.constants.refine_starts = j.at("refine_starts");
    c.constants.refine_max_evaluations = j.at("refine_max_evaluations");
    c.constants.gamma = j.at("gamma");
    c.constants.gamma_factor = j.at("gamma_factor");
    c.constants.critic_bound_method =
        CriticBoundMethodFromString(j.at("critic_bound_method").get<std::string>());
    c.constants.phi_cM = j.at("phi_cM");
    c.constants.eps_cM = j.at("eps_cM");
    c.constants.fit_duration_s = j.at("fit_duration_s");
    c.falsify.starts = j.at("falsify_starts");
    c.falsify.local_max_evaluations = j.at("falsify_local_max_evaluations");
    c.falsify.global_max_evaluations = j.at("falsify_global_max_evaluations");
    for (const CheckStage& stage : CheckStages()) {
      if (!j.at(std::string(stage.config_key)).get<bool>()) c.skipped_stages.emplace(stage.name);
    }
    c.trajectory_duration_s = j.at("trajectory_duration_s");
    c.discretization_states = j.at("discretization_states");
    c.lyapunov.controller = j.value("controller", c.lyapunov.controller);
    c.constants.controller = c.lyapunov.controller;
    c.constants.seed = c.seed;
    c.falsify.seed = c.seed;
    c.sampling.seed = c.seed;
    return c;
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("config: ") + e.what());
  }
}

void Postprocess(const controller::RunSpec& sc, const VerifyRunConfig& cfg, VerifyOutcome* out) {
  const auto t0 = std::chrono::steady_clock::now();
  out->summaries = Summarize(out->records, cfg.samplers);
  out->max_sample_J_norm = 0.0;
  for (const auto& r : out->records) {
    if (r.ok) out->max_sample_J_norm = std::max(out->max_sample_J_norm, r.J_norm);
  }
  if (!out->complete) return;
  for (const CheckStage& stage : CheckStages()) {
    if (cfg.RunsStage(stage.name)) stage.run(sc, cfg, out);
  }
  out->verdicts = ComputeVerdicts(*out);
  out->post_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace lyapac::verify
