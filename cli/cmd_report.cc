#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "cli/commands.h"
#include "reports/progress.h"
#include "reports/report.h"
#include "reports/report_sections.h"
#include "reports/run_directory.h"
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
  std::vector<std::string> overrides;
};

// Saves a screenshot of index.html with headless Chromium when it is installed.
void Screenshot(const std::filesystem::path& dir) {
  const char* candidates[] = {"/usr/bin/chromium", "/usr/bin/chromium-browser"};
  for (const char* c : candidates) {
    if (!std::filesystem::exists(c)) continue;
    const std::string cmd =
        std::string(c) +
        " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
        "--disable-background-networking --disable-component-update --disable-sync "
        "--user-data-dir=" +
        (dir / ".chromium").string() +
        " --window-size=1200,3000 --screenshot=" + (dir / "screenshot.png").string() + " file://" +
        std::filesystem::absolute(dir / "index.html").string() + " >/dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0) std::cerr << "lyapac: warning: chromium screenshot failed\n";
    std::error_code ec;
    std::filesystem::remove_all(dir / ".chromium", ec);
    return;
  }
  std::cerr << "lyapac: note: chromium not installed; no screenshot\n";
}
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
  rep->add_option("--gap-horizon-s", args->gap_horizon_s,
                  "Horizon of the optimality-gap study [s] (default 5, --quick 1; 0 skips it)");
  rep->add_option("--verify-samples", args->verify_samples,
                  "Sampled states of the verification sweep (default: the scenario's "
                  "verify_samples, --quick 2000; 0 skips it)");
  rep->add_option("--threads", args->threads,
                  "Threads of the verification sweep (default: all cores)");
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
    // Stage weights: one per controller run, the figures, and the longer gap and verify stages.
    reports::Progress progress(static_cast<double>(s.controllers.size()) + 1.0 +
                               (horizon > 0 ? 1.0 : 0.0) + (samples > 0 ? 2.2 : 0.0));
    const auto runs = reports::RunControllers(s, &progress);
    std::vector<reports::ReportSection> sections;
    reports::RunDirectory dir(args->out);
    if (horizon > 0.0) {
      sections.push_back(reports::GapSection(s, args->scenario, ov, horizon, &dir, &progress));
    }
    if (samples > 0) {
      sections.push_back(reports::VerifySection(s, args->scenario, ov, samples,
                                                args->quick ? 20 : 200, threads, &dir, &progress));
    }
    reports::WriteReport(s, runs, sections, &dir, &progress);
    dir.Commit();
    progress.Finish();
    if (!args->no_screenshot) Screenshot(args->out);
    std::cout << "report: " << args->out << "/index.html, " << args->out << "/report.md\n";
    for (const auto& r : runs) {
      const auto& m = r.result.summary;
      std::printf("  %-12s rms %9.3f mm  final %9.3f mm  time to 1 cm %s\n", r.name.c_str(),
                  m.rms_error_m * 1e3, m.final_error_m * 1e3,
                  m.time_to_1cm_s ? (std::to_string(*m.time_to_1cm_s) + " s").c_str() : "never");
    }
  });
}

}  // namespace lyapac::cli
