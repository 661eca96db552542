#include <algorithm>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "cli/commands.h"
#include "reports/report_run.h"
#include "scenarios/scenario.h"

namespace lyapac::cli {

namespace {
struct ReportArgs {
  std::string scenario;
  std::string out;
  bool quick = false;
  bool no_screenshot = false;
  double gap_horizon_s = -1.0;
  long long verify_samples = -1;
  int threads = 0;
  std::string certificate;
  std::vector<std::string> overrides;
};

}  // namespace

void RegisterReportCommands(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* rep =
      app.add_subcommand("report", "Every controller, the figures, the verdicts: one report");
  rep->add_option("scenario", args->scenario, "Scenario YAML file")->required();
  rep->add_option("--out", args->out, "Run directory to write")->required();
  rep->add_flag("--quick", args->quick, "Small run: 5 s simulations, small sweeps");
  rep->add_flag("--no-screenshot", args->no_screenshot, "Skip the headless-browser screenshot");
  rep->add_option("--set", args->overrides, "key.path=value override (repeatable)");
  AddWeightsOption(rep, &args->overrides);
  rep->add_option("--gap-horizon-s", args->gap_horizon_s,
                  "Horizon of the optimality-gap study [s] (default 5, --quick 1; 0 skips it)");
  rep->add_option("--verify-samples", args->verify_samples,
                  "Sampled states of the verification sweep (default: the scenario's "
                  "verify_samples, --quick 2000; 0 skips it)");
  rep->add_option("--threads", args->threads,
                  "Threads of the verification sweep (default: all cores)");
  rep->add_option("--certificate", args->certificate,
                  "certificate.json of `lyapac certify` to show in the ac-certified section");
  rep->callback([args] {
    std::vector<std::string> ov = args->overrides;
    if (args->quick) ov.insert(ov.begin(), "duration_s=5");
    const scenarios::Scenario s = scenarios::LoadScenario(args->scenario, ov);
    const double horizon =
        args->gap_horizon_s >= 0.0 ? args->gap_horizon_s : (args->quick ? 1.0 : 5.0);
    const long long samples =
        args->verify_samples >= 0 ? args->verify_samples : (args->quick ? 2000 : s.verify_samples);
    const int threads = args->threads > 0
                            ? args->threads
                            : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    if (args->threads < 0)
      throw std::invalid_argument("--threads: expected >= 1, got " + std::to_string(args->threads));
    reports::ReportJob job;
    job.scenario_path = args->scenario;
    job.overrides = ov;
    job.gap_horizon_s = horizon;
    job.verify_samples = samples;
    job.discretization_states = args->quick ? 20 : 200;
    job.threads = threads;
    if (!args->certificate.empty()) {
      std::ifstream in(args->certificate);
      if (!in || !nlohmann::json::accept(in))
        throw std::invalid_argument("--certificate: cannot read JSON from '" + args->certificate +
                                    "'");
    }
    job.certificate_path = args->certificate;
    job.screenshot = !args->no_screenshot;
    const auto runs = reports::RunReport(s, job, args->out);
    std::cout << reports::ReportConsoleSummary(args->out, runs);
  });
}

}  // namespace lyapac::cli
