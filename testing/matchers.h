#pragma once
/// GoogleTest matchers over lyapac's verification checks, for a user's own test suite
/// (README "Bound-checking suites"), in namespace lyapac::bounds (library lyapac::testing;
/// lyapac::testing is a deprecated alias of the namespace, testing/checks.h):
///
///   EXPECT_THAT(make_controller, DecreasesLyapunovOn(region, options));   // factory
///   EXPECT_THAT(run, StaysInsideUubBall(0.01));      // controller::SimulationResult or steps
///   EXPECT_THAT(summary, IsKktPoint(problem, 1e-6)); // solvers::Summary or solvers::Trajectory
///   EXPECT_THAT(make_controller, HasOptimalityGapBelow(0.25, horizon));
///
/// On failure each prints the numbers (margin, state, constants) and the path of a JSON file
/// holding the worst state found (testing/checks.h: ReplayLyapunovDecrease, ReadTrajectoryFile
/// read them back). Deterministic for a seed; default budgets keep a test to seconds.

#include <gmock/gmock.h>

#include <functional>
#include <limits>
#include <memory>
#include <ostream>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "testing/checks.h"
#include "testing/scenario_setup.h"

namespace lyapac::bounds {

namespace detail_matchers {

// %g-style text of a number for the matchers' descriptions.
inline std::string Num(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

template <typename Check>
class CheckMatcher {
 public:
  explicit CheckMatcher(Check check) : check_(std::move(check)) {}
  template <typename T>
  bool MatchAndExplain(const T& subject, ::testing::MatchResultListener* listener) const {
    const auto result = check_(subject);
    *listener << "\n" << result.Describe();
    return result.holds();
  }
  void DescribeTo(std::ostream* os) const { *os << check_.description(); }
  void DescribeNegationTo(std::ostream* os) const { *os << "not " << check_.description(); }

 private:
  Check check_;
};

template <typename Check>
::testing::PolymorphicMatcher<CheckMatcher<Check>> Make(Check check) {
  return ::testing::MakePolymorphicMatcher(CheckMatcher<Check>(std::move(check)));
}

struct DecreaseCheck {
  LyapunovRegion region;
  LyapunovDecreaseOptions options;
  template <typename F>
  LyapunovDecreaseResult operator()(const F& make) const {
    return CheckLyapunovDecrease(ControllerFactory(make), region, options);
  }
  std::string description() const {
    return "makes V(e) = ½eᵀQe decrease in one step on the true plant at every sampled state "
           "with " +
           std::to_string(region.error_min_m) + " m ≤ ‖e‖ ≤ " + std::to_string(region.error_max_m) +
           " m";
  }
};

struct UubCheck {
  double radius_m;
  std::string dir;
  UubBallResult operator()(const controller::SimulationResult& run) const {
    return CheckUubBall(run.steps, radius_m, dir);
  }
  UubBallResult operator()(const std::vector<controller::StepRecord>& steps) const {
    return CheckUubBall(steps, radius_m, dir);
  }
  UubBallResult operator()(const NamedRun& run) const {
    return CheckUubBall(run.result.steps, radius_m, dir);
  }
  std::string description() const {
    return "enters the ball ‖e‖ ≤ " + Num(radius_m) + " m and stays";
  }
};

struct KktCheck {
  const solvers::TrackingProblem* problem;
  double tol;
  std::string dir;
  KktResult operator()(const solvers::Summary& s) const {
    return CheckKkt(*problem, s.solution, tol, s.kkt_residual, dir);
  }
  KktResult operator()(const solvers::Trajectory& t) const {
    return CheckKkt(*problem, t, tol, std::numeric_limits<double>::quiet_NaN(), dir);
  }
  std::string description() const {
    return "is a first-order (KKT) point of the tracking problem to " + Num(tol);
  }
};

struct GapCheck {
  double threshold;
  GapHorizon horizon;
  GapCheckOptions options;
  template <typename F>
  GapCheckResult operator()(const F& make) const {
    return CheckOptimalityGap(ControllerFactory(make), threshold, horizon, options);
  }
  std::string description() const {
    return "has a relative optimality gap below " + Num(threshold) + " over " +
           Num(horizon.horizon_s) + " s";
  }
};

}  // namespace detail_matchers

/// Matches a controller factory (any callable returning std::unique_ptr<KinematicController>)
/// whose controller makes V(e) = ½eᵀQe decrease, ΔV < 0, in one step on the true plant at every
/// state drawn from `region` (testing/checks.h CheckLyapunovDecrease): the one-step
/// decrease behind (eq. 22)'s UUB claim, for V of the cost's Q (eq. 5).
inline auto DecreasesLyapunovOn(const LyapunovRegion& region,
                                const LyapunovDecreaseOptions& options = {}) {
  return detail_matchers::Make(detail_matchers::DecreaseCheck{region, options});
}

/// Matches a run (controller::SimulationResult, its steps or a NamedRun) whose error enters the
/// ball ‖e‖ ≤ radius_m and stays to the end (the UUB claim of (eq. 22)).
inline auto StaysInsideUubBall(double radius_m, const std::string& counterexample_dir = "") {
  return detail_matchers::Make(detail_matchers::UubCheck{radius_m, counterexample_dir});
}

/// Matches a solvers::Summary or solvers::Trajectory that is a first-order point of `problem`
/// to `tol`: dynamics residual, bound violation and the projected reduced gradient (co-states of
/// (eq. 7)) all ≤ tol. `problem` must outlive the matcher.
inline auto IsKktPoint(const solvers::TrackingProblem& problem, double tol,
                       const std::string& counterexample_dir = "") {
  return detail_matchers::Make(detail_matchers::KktCheck{&problem, tol, counterexample_dir});
}

/// Matches a controller factory whose cost (eq. 5, truncated at the horizon) is within a
/// relative gap `threshold` of the Ipopt optimum over `horizon`, the ground truth converged.
inline auto HasOptimalityGapBelow(double threshold, const GapHorizon& horizon,
                                  const GapCheckOptions& options = {}) {
  return detail_matchers::Make(detail_matchers::GapCheck{threshold, horizon, options});
}

}  // namespace lyapac::bounds

namespace lyapac::bounds {
/// How GoogleTest prints a NamedRun: its controller, steps and final error.
inline void PrintTo(const NamedRun& run, std::ostream* os) {
  const controller::SimulationSummary& s = run.result.summary;
  *os << "a run of " << run.controller << ": " << s.steps << " steps (" << s.duration_s
      << " s), final ‖e‖ = " << s.final_error_m << " m, rms ‖e‖ (last 20 %) = " << s.rms_error_m
      << " m";
}
}  // namespace lyapac::bounds

namespace lyapac::controller {
/// How GoogleTest prints a lyapac::bounds::ControllerFactory in a failure's "Actual:" line
/// (found by argument-dependent lookup through the factory's result type): the name and T of
/// the controller it makes (it is called once to find out).
inline void PrintTo(const std::function<std::unique_ptr<KinematicController>()>& make,
                    std::ostream* os) {
  if (!make) {
    *os << "an empty controller factory";
    return;
  }
  try {
    const std::unique_ptr<KinematicController> c = make();
    if (!c) {
      *os << "a controller factory returning null";
      return;
    }
    *os << "a controller factory making '" << c->name() << "' (T = " << c->common().sample_time_s
        << " s)";
  } catch (const std::exception& e) {
    *os << "a controller factory that throws: " << e.what();
  }
}

/// How GoogleTest prints a SimulationResult (instead of its bytes): steps, duration and final
/// error. It does not record its controller: lyapac::bounds::ScenarioSetUp::Simulate returns a
/// NamedRun, which prints it.
inline void PrintTo(const SimulationResult& run, std::ostream* os) {
  const SimulationSummary& s = run.summary;
  *os << "a run of " << s.steps << " steps (" << s.duration_s
      << " s), final ‖e‖ = " << s.final_error_m << " m, rms ‖e‖ (last 20 %) = " << s.rms_error_m
      << " m";
}
}  // namespace lyapac::controller
