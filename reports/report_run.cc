#include "reports/report_run.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <system_error>

#include "controller/registry.h"
#include "reports/certified_section.h"
#include "reports/progress.h"
#include "reports/report_sections.h"
#include "reports/run_directory.h"

namespace lyapac::reports {

std::vector<ControllerRun> RunReport(const scenarios::Scenario& s, const ReportJob& job,
                                     const std::string& out_dir) {
  const double horizon = job.gap_horizon_s;
  const std::int64_t samples = job.verify_samples;
  // Stage weights: one per controller run, the figures, and the longer gap and verify stages.
  // The verified controller's section when a listed controller has a Lyapunov filter.
  const bool certified = std::any_of(s.controllers.begin(), s.controllers.end(), [](const auto& n) {
    const controller::ControllerEntry* entry = controller::FindController(n);
    return entry && entry->filtered;
  });
  Progress progress(static_cast<double>(s.controllers.size()) + 1.0 + (horizon > 0 ? 1.0 : 0.0) +
                    (samples > 0 ? 2.2 : 0.0) + (certified ? 0.5 : 0.0));
  auto runs = RunControllers(s, &progress);
  std::vector<ReportSection> sections;
  RunDirectory dir(out_dir);
  if (horizon > 0.0) {
    sections.push_back(GapSection(s, job.scenario_path, job.overrides, horizon, &dir, &progress));
  }
  if (samples > 0) {
    sections.push_back(VerifySection(s, job.scenario_path, job.overrides, samples,
                                     job.discretization_states, job.threads, &dir, &progress));
  }
  if (certified) sections.push_back(CertifiedSection(s, job.certificate_path, horizon, &progress));
  WriteReport(s, runs, sections, &dir, &progress);
  if (job.screenshot) ScreenshotIndexHtml(dir.StagedPath(""));
  dir.Commit();
  progress.Finish();
  return runs;
}

void ScreenshotIndexHtml(const std::filesystem::path& dir) {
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

std::string ReportConsoleSummary(const std::string& out_dir,
                                 const std::vector<ControllerRun>& runs) {
  std::string s = "report: " + out_dir + "/index.html, " + out_dir + "/report.md\n";
  char b[512];
  for (const auto& r : runs) {
    const auto& m = r.result.summary;
    std::snprintf(b, sizeof b, "  %-12s rms %9.3f mm  final %9.3f mm  time to 1 cm %s\n",
                  r.name.c_str(), m.rms_error_m * 1e3, m.final_error_m * 1e3,
                  m.time_to_1cm_s ? (std::to_string(*m.time_to_1cm_s) + " s").c_str() : "never");
    s += b;
  }
  return s;
}

}  // namespace lyapac::reports
