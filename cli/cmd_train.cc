// lyapac train: ac-certified's trained correction (verify/train.h) into weights.json.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "reports/run_directory.h"
#include "reports/weights_report.h"
#include "scenarios/scenario.h"
#include "verify/train.h"

namespace lyapac::cli {

namespace {

struct TrainArgs {
  std::string scenario;
  std::string out;
  long long seed = -1;
  int threads = 0;
  verify::TrainOptions options;
  std::vector<std::string> overrides;
};

void RunTrain(const TrainArgs& a) {
  if (a.seed < -1)
    throw std::invalid_argument("--seed: expected >= 0, got " + std::to_string(a.seed));
  verify::TrainOptions o = a.options;
  o.threads = a.threads;
  if (a.seed >= 0) o.seed = static_cast<std::uint64_t>(a.seed);
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  if (a.out.empty()) throw std::invalid_argument("--out: expected a file path, got ''");
  // The training scenario without weights: weights are trained from the prior, never on top of
  // other weights.
  std::vector<std::string> ov = a.overrides;
  ov.push_back("ac_certified.weights=''");
  const scenarios::Scenario s = scenarios::LoadScenario(a.scenario, ov);
  verify::TrainResult r = verify::TrainCorrection(
      s.run(), o, [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); });
  reports::WriteFileAtomic(a.out, reports::TrainedWeightsText(s, o, &r));
  std::printf("%s\n  wrote %s\n", reports::TrainSummaryLine(s.name, r).c_str(), a.out.c_str());
}

}  // namespace

void RegisterTrainCommands(CLI::App& app) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* t = app.add_subcommand(
      "train",
      "Fit ac-certified's correction to the ground truth's optimal command (eq. 12 with the "
      "optimum's co-state); load it with --weights FILE");
  t->add_option("scenario", a->scenario, "Scenario YAML file")->required();
  t->add_option("--out", a->out, "weights.json to write")->required();
  t->add_option("--seed", a->seed,
                "Seed of the perturbed states and the multi-start (default: "
                "the scenario's)");
  t->add_option("--threads", a->threads, "Worker threads (results do not depend on it)");
  verify::TrainOptions& o = a->options;
  t->add_option("--horizon-s", o.horizon_s, "Horizon of the optimum the labels come from [s]")
      ->capture_default_str();
  t->add_option("--data-end-s", o.data_end_s, "Label the optimum's states with t <= this [s]")
      ->capture_default_str();
  t->add_option("--label-horizon-s", o.label_horizon_s,
                "Horizon of each perturbed state's re-solve [s]")
      ->capture_default_str();
  t->add_option("--perturbation-rad", o.perturbation_rad, "sigma of the q1..q5 perturbation")
      ->capture_default_str();
  t->add_option("--perturbation-every", o.perturbation_every_steps,
                "Perturbed states every this many steps of the optimum")
      ->capture_default_str();
  t->add_option("--perturbations", o.perturbations_per_state, "Perturbed states at each")
      ->capture_default_str();
  t->add_option("--label-steps", o.label_steps, "States kept from each re-solve")
      ->capture_default_str();
  t->add_option("--ridge", o.ridge, "Ridge on the scaled normal equations")->capture_default_str();
  t->add_option("--gate-low-m", o.gate_low_m, "The correction is off for |e| <= this [m]")
      ->capture_default_str();
  t->add_option("--gate-high-m", o.gate_high_m, "... and fully on for |e| >= this [m]")
      ->capture_default_str();
  t->add_option("--perturbed-starts", o.multi_start.perturbed_starts,
                "Seeded perturbed starts of the ground truth's multi-start")
      ->capture_default_str();
  t->add_option("--set", a->overrides, "key.path=value scenario override (repeatable)")
      ->allow_extra_args(false);
  t->callback([a] { RunTrain(*a); });
}

}  // namespace lyapac::cli
