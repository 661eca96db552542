#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "controller/registry.h"
#include "controller/simulation.h"
#include "reports/simulation_report.h"
#include "scenarios/scenario.h"

namespace lyapac::cli {

namespace {
struct SimulateArgs {
  std::string scenario;
  std::string out;
  double duration_s = -1.0;
  std::string controller;
  long long seed = -1;
  std::vector<std::string> overrides;
};
}  // namespace

void RegisterSimulateCommands(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* sim = app.add_subcommand("simulate", "Closed-loop simulation of a scenario");
  sim->add_option("scenario", args->scenario, "Scenario YAML file")->required();
  sim->add_option("--out", args->out, "Run directory to write")->required();
  sim->add_option("--duration-s", args->duration_s, "Duration [s] (overrides the scenario)");
  sim->add_option("--controller", args->controller,
                  controller::ControllerNameList("|") + " (overrides the scenario)");
  sim->add_option("--seed", args->seed, "Seed (overrides the scenario)");
  sim->add_option("--set", args->overrides, "key.path=value override (repeatable)")
      ->allow_extra_args(false);
  AddWeightsOption(sim, &args->overrides);
  sim->callback([args] {
    std::vector<std::string> ov = args->overrides;
    if (args->duration_s >= 0.0) ov.push_back("duration_s=" + std::to_string(args->duration_s));
    if (!args->controller.empty()) ov.push_back("controller=" + args->controller);
    if (args->seed >= 0) ov.push_back("seed=" + std::to_string(args->seed));
    if (args->duration_s == 0.0)
      throw std::invalid_argument("--duration-s: expected a value > 0, got 0");
    // Everything is validated before anything is written.
    const scenarios::Scenario s = scenarios::LoadScenario(args->scenario, ov);
    const controller::SimulationResult result = reports::SimulateScenario(s);
    std::cout << reports::WriteSimulationRun(args->out, s, result);
  });
}

}  // namespace lyapac::cli
