// CheckUubBall: a run's error enters the ball ‖e‖ ≤ r and stays (eq. 22).
#include <cstdio>
#include <stdexcept>
#include <string>

#include "testing/checks.h"
#include "testing/detail/json_util.h"
#include "verify/claims.h"

namespace lyapac::bounds {

using detail_json::ToJson;

namespace {

nlohmann::json StepJson(const std::vector<controller::StepRecord>& steps, const UubBallResult& r) {
  const controller::StepRecord& w = r.worst;
  const std::size_t k = static_cast<std::size_t>(r.worst_step);
  // x_d(k+1): the next record's reference (the last step has none: x_d(k) then).
  const Vector3d x_d_next = k + 1 < steps.size() ? steps[k + 1].x_d : w.x_d;
  return {{"kind", std::string(verify::kUubBallClaim)},
          {"what", r.entry_step < 0 ? "the run's closest step to the ball (it never enters)"
                                    : "the run's largest ‖e‖ after it entered the ball"},
          {"index", r.worst_step},
          {"k", r.worst_step},
          {"t_s", w.t},
          {"q", ToJson(w.q)},
          {"e", ToJson(w.e)},
          {"x_d", ToJson(w.x_d)},
          {"x_d_next", ToJson(x_d_next)},
          {"u", ToJson(w.u)},
          {"radius_m", r.radius_m},
          {"entry_step", r.entry_step},
          {"exits_after_entry", r.exits_after_entry},
          {"found", {{"e_norm_m", w.e_norm}}}};
}

}  // namespace

UubBallResult CheckUubBall(const std::vector<controller::StepRecord>& steps, double radius_m,
                           const std::string& counterexample_dir) {
  if (!(radius_m > 0.0)) {
    throw std::invalid_argument("radius_m: expected > 0, got " + std::to_string(radius_m));
  }
  if (steps.empty()) throw std::invalid_argument("run: expected at least one step, got none");
  UubBallResult r;
  r.radius_m = radius_m;
  r.steps = static_cast<int>(steps.size());
  for (int k = 0; k < r.steps; ++k) {
    const double n = steps[k].e_norm;
    if (r.entry_step < 0) {
      if (n <= radius_m) {
        r.entry_step = k;
        r.worst_step = k;
        r.worst_e_norm_m = n;
      } else if (r.worst_step < 0 || n < r.worst_e_norm_m) {
        r.worst_step = k;  // closest approach so far
        r.worst_e_norm_m = n;
      }
      continue;
    }
    if (n > radius_m) ++r.exits_after_entry;
    if (n > r.worst_e_norm_m) {
      r.worst_step = k;
      r.worst_e_norm_m = n;
    }
  }
  r.worst = steps[static_cast<std::size_t>(r.worst_step)];
  if (!r.holds()) {
    r.counterexample_file = WriteCounterexampleFile(
        counterexample_dir, std::string(verify::kUubBallClaim), StepJson(steps, r));
  }
  return r;
}

std::string UubBallResult::Describe() const {
  char b[512];
  std::string s;
  if (entry_step < 0) {
    std::snprintf(b, sizeof b,
                  "never enters ‖e‖ ≤ %.6g m in %d steps; closest ‖e‖ = %.9g m at step %d (t = "
                  "%.6g s)\n",
                  radius_m, steps, worst_e_norm_m, worst_step, worst.t);
  } else {
    std::snprintf(b, sizeof b,
                  "enters ‖e‖ ≤ %.6g m at step %d, then %d of the %d later steps lie outside; "
                  "largest ‖e‖ after entry %.9g m at step %d (t = %.6g s)\n",
                  radius_m, entry_step, exits_after_entry, steps - entry_step - 1, worst_e_norm_m,
                  worst_step, worst.t);
  }
  s += b;
  std::snprintf(b, sizeof b,
                "  q = [%.9g, %.9g, %.9g, %.9g, %.9g, %.9g] rad, e = [%.9g, %.9g, %.9g] m\n",
                worst.q(0), worst.q(1), worst.q(2), worst.q(3), worst.q(4), worst.q(5), worst.e(0),
                worst.e(1), worst.e(2));
  s += b;
  if (!counterexample_file.empty()) {
    s += "counterexample: " + counterexample_file +
         " (the step's state; ReplayLyapunovDecrease(file, controller) re-runs it)\n";
  }
  return s;
}

}  // namespace lyapac::bounds
