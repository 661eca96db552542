#include "reports/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace lyapac::reports {

Progress::Progress(double total_units, bool enabled)
    : total_(std::max(total_units, 1e-9)), enabled_(enabled), tty_(::isatty(STDERR_FILENO) != 0) {
  start_ = last_print_ = std::chrono::steady_clock::now();
}

void Progress::Stage(const std::string& name, double units) {
  base_ += stage_units_;
  stage_ = name;
  stage_units_ = units;
  stage_done_ = 0.0;
  Print(true);
}

void Progress::Update(double done) {
  stage_done_ = std::min(done, stage_units_);
  Print(false);
}

void Progress::Print(bool force) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since_print = std::chrono::duration<double>(now - last_print_).count();
  if (!force && since_print < (tty_ ? 0.2 : 5.0)) return;
  last_print_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double frac = std::clamp((base_ + stage_done_) / total_, 0.0, 1.0);
  const double eta = frac > 1e-6 ? elapsed * (1.0 - frac) / frac : 0.0;
  if (tty_) {
    const int width = 30;
    const int fill = static_cast<int>(frac * width);
    std::fprintf(stderr, "\r[%.*s%*s] %5.1f%%  %-28.28s  elapsed %5.0fs  ETA %5.0fs", fill,
                 "##############################", width - fill, "", 100.0 * frac, stage_.c_str(),
                 elapsed, eta);
  } else {
    std::fprintf(stderr, "progress: %5.1f%%  stage %s  elapsed %.0fs  ETA %.0fs\n", 100.0 * frac,
                 stage_.c_str(), elapsed, eta);
  }
  std::fflush(stderr);
}

void Progress::Finish() {
  if (!enabled_) return;
  base_ = total_;
  stage_units_ = stage_done_ = 0.0;
  stage_ = "done";
  Print(true);
  if (tty_) std::fprintf(stderr, "\n");
}

}  // namespace lyapac::reports
