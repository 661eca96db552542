#pragma once
/// Progress display on stderr: a bar with stage, percent, rate and ETA when stderr is a
/// terminal, a line every few seconds otherwise.

#include <chrono>
#include <cstdint>
#include <string>

namespace lyapac::reports {

class Progress {
 public:
  /// total_units: the sum of the work of every stage (any unit).
  explicit Progress(double total_units, bool enabled = true);
  /// Starts a named stage of `units` work.
  void Stage(const std::string& name, double units);
  /// Marks `done` of the current stage's units as finished.
  void Update(double done);
  /// Ends the display with a final line.
  void Finish();

 private:
  void Print(bool force);
  double total_;
  double base_ = 0.0;  // units of finished stages
  double stage_units_ = 0.0;
  double stage_done_ = 0.0;
  std::string stage_;
  bool enabled_;
  bool tty_;
  std::chrono::steady_clock::time_point start_, last_print_;
};

}  // namespace lyapac::reports
