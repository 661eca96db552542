#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "reports/progress.h"
#include "reports/report.h"
#include "reports/run_directory.h"
#include "scenarios/scenario.h"

namespace lyapac::cli {

namespace {
struct ReportArgs {
  std::string scenario;
  std::string out;
  bool quick = false;
  bool no_screenshot = false;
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
  rep->callback([args] {
    std::vector<std::string> ov = args->overrides;
    if (args->quick) ov.insert(ov.begin(), "duration_s=5");
    const scenarios::Scenario s = scenarios::LoadScenario(args->scenario, ov);
    reports::Progress progress(static_cast<double>(s.controllers.size()) + 1.0);
    const auto runs = reports::RunControllers(s, &progress);
    std::vector<reports::ReportSection> sections;
    reports::RunDirectory dir(args->out);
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
