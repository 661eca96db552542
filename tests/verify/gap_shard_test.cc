#include "verify/gap_shard.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "scenarios/scenario.h"
#include "solvers/riccati_solver.h"
#include "solvers/task_map.h"
#include "verify/optimality_gap.h"

namespace lyapac::verify {
namespace {

std::uint64_t Bits(double v) { return std::bit_cast<std::uint64_t>(v); }

// Every bit of a and b agrees, element by element.
::testing::AssertionResult SameBits(const std::vector<Vector6d>& a,
                                    const std::vector<Vector6d>& b) {
  if (a.size() != b.size()) {
    return ::testing::AssertionFailure() << "sizes " << a.size() << " vs " << b.size();
  }
  for (size_t k = 0; k < a.size(); ++k) {
    for (int j = 0; j < kNumJoints; ++j) {
      if (Bits(a[k][j]) != Bits(b[k][j])) {
        return ::testing::AssertionFailure() << "[" << k << "][" << j << "]: " << HexDouble(a[k][j])
                                             << " vs " << HexDouble(b[k][j]);
      }
    }
  }
  return ::testing::AssertionSuccess();
}

TEST(GapShard, HexFloatsRoundTripEveryBit) {
  std::vector<double> values = {0.0,
                                -0.0,
                                1.0,
                                0.1,
                                -1.0 / 3.0,
                                std::numbers::pi,
                                1e-10,
                                std::numeric_limits<double>::min(),
                                std::numeric_limits<double>::denorm_min(),
                                -std::numeric_limits<double>::denorm_min(),
                                std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::lowest(),
                                std::numeric_limits<double>::epsilon(),
                                std::numeric_limits<double>::infinity(),
                                -std::numeric_limits<double>::infinity(),
                                std::numeric_limits<double>::quiet_NaN(),
                                -std::numeric_limits<double>::quiet_NaN()};
  // And random bit patterns (fixed seed), NaN payloads other than the default excepted.
  std::mt19937_64 rng(20240528);
  for (int i = 0; i < 20000; ++i) {
    const double v = std::bit_cast<double>(rng());
    if (!std::isnan(v)) values.push_back(v);
  }
  for (double v : values) {
    const std::string text = HexDouble(v);
    EXPECT_EQ(Bits(DoubleFromHex(text, "v")), Bits(v)) << text;
  }
  EXPECT_THROW(DoubleFromHex("0x1.8p+1x", "field"), std::invalid_argument);
  EXPECT_THROW(DoubleFromHex("", "field"), std::invalid_argument);
  try {
    DoubleFromHex("one", "starts[2].cost");
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("starts[2].cost: expected a hex float, got 'one'"),
              std::string::npos)
        << e.what();
  }
}

// A real solve (a fixed-Jacobian problem, the Riccati backend) written and read back: every
// field the gap reads is the same, doubles bit for bit.
TEST(GapShard, ASolvedStartRoundTripsBitForBit) {
  Matrix36d A;
  A << 0.3, -0.2, 0.1, 0.05, 0.0, 0.02,  //
      0.1, 0.4, -0.1, 0.0, 0.05, 0.0,    //
      -0.05, 0.1, 0.35, 0.02, 0.0, 0.05;
  solvers::TrackingProblemSpec spec;
  spec.sample_time_s = 0.01;
  const int N = 30;
  for (int k = 0; k <= N; ++k) spec.x_d.push_back(Vector3d(0.1 + 0.003 * k, -0.05, 0.02));
  spec.u_d.assign(N, Vector6d::Zero());
  spec.enforce_speed_limits = true;
  spec.qd_max_rad_s = Vector6d::Constant(0.5);
  const solvers::TrackingProblem p(
      std::make_shared<solvers::AffineTaskMap>(A, Vector3d::Zero(), Vector6d::Zero()), spec);
  const std::vector<Vector6d> path(N + 1, Vector6d::Zero());
  const std::vector<NamedStart> starts = BuildStarts(p, path, {}, {}, {});
  const StartSolves solves = SolveStarts(
      p, path, starts,
      [](const solvers::TrackingProblem& q, const solvers::Trajectory& g) {
        return solvers::RiccatiSolver({}).Solve(q, &g);
      },
      false, {}, StartShard{1, 3});
  ASSERT_FALSE(solves.solved.empty());
  for (const SolvedStart& s : solves.solved) {
    EXPECT_EQ(s.index % 3, 1);
    const SolvedStart t = SolvedStartFromJson(nlohmann::json::parse(ToJson(s).dump()));
    EXPECT_EQ(t.index, s.index);
    EXPECT_EQ(t.outcome.name, s.outcome.name);
    EXPECT_EQ(t.outcome.status, s.outcome.status);
    EXPECT_EQ(t.outcome.converged, s.outcome.converged);
    EXPECT_EQ(Bits(t.outcome.cost), Bits(s.outcome.cost));
    EXPECT_EQ(Bits(t.outcome.start_cost), Bits(s.outcome.start_cost));
    EXPECT_EQ(Bits(t.outcome.solve_time_s), Bits(s.outcome.solve_time_s));
    EXPECT_EQ(t.outcome.iterations, s.outcome.iterations);
    EXPECT_EQ(t.outcome.failure, s.outcome.failure);
    const solvers::Summary &a = s.summary, &b = t.summary;
    EXPECT_EQ(b.backend, a.backend);
    EXPECT_EQ(b.status, a.status);
    EXPECT_EQ(b.message, a.message);
    EXPECT_EQ(b.iterations, a.iterations);
    for (auto [x, y] : {std::pair{a.cost, b.cost},
                        {a.solve_time_s, b.solve_time_s},
                        {a.constraint_violation, b.constraint_violation},
                        {a.kkt_residual, b.kkt_residual},
                        {a.reduced_gradient, b.reduced_gradient}}) {
      EXPECT_EQ(Bits(y), Bits(x)) << HexDouble(x) << " vs " << HexDouble(y);
    }
    EXPECT_TRUE(SameBits(a.solution.q, b.solution.q)) << s.outcome.name;
    EXPECT_TRUE(SameBits(a.solution.u, b.solution.u)) << s.outcome.name;
  }
  nlohmann::json bad = ToJson(solves.solved.front());
  bad["summary"].erase("u");
  EXPECT_THROW(SolvedStartFromJson(bad), std::invalid_argument);
}

TEST(GapShard, GapOptionsRoundTripAndNameABadField) {
  GapOptions o;
  o.horizon_s = 0.3;
  o.controllers = {"clik", "dls"};
  o.enforce_speed_limits = false;
  o.enforce_position_limits = false;
  o.initial_guess = GapInitialGuess::kMultiStart;
  o.multi_start.perturbed_starts = 5;
  o.multi_start.perturbation_fraction = 0.1;
  o.multi_start.continuation = false;
  o.multi_start.cluster_cost_rel_tol = 3e-9;
  o.seed = 18446744073709551615ull;
  o.backend = solvers::Backend::kCeres;
  o.ipopt.tol = 1.0 / 3.0 * 1e-9;
  o.ipopt.numeric_options["bound_push"] = 1e-3;
  o.ipopt.string_options["mu_strategy"] = "adaptive";
  o.ipopt.integer_options["max_iter"] = 17;
  o.riccati.tol = 0.1 * 1e-8;
  o.riccati.unconstrained_first = true;
  o.cross_check_ipopt = false;
  o.cross_check_nlopt = true;
  o.deadline_s = 2.0 / 3.0;
  o.deadline_radius_m = 0.1 / 3.0;
  const nlohmann::json j = ToJson(o);
  const GapOptions r = GapOptionsFromJson(nlohmann::json::parse(j.dump()));
  EXPECT_EQ(ToJson(r), j);
  EXPECT_EQ(Bits(r.ipopt.tol), Bits(o.ipopt.tol));
  EXPECT_EQ(Bits(r.riccati.tol), Bits(o.riccati.tol));
  EXPECT_EQ(r.seed, o.seed);
  EXPECT_EQ(Bits(*r.deadline_s), Bits(*o.deadline_s));
  EXPECT_EQ(Bits(r.deadline_radius_m), Bits(o.deadline_radius_m));
  EXPECT_EQ(r.enforce_speed_limits, std::optional<bool>(false));
  EXPECT_EQ(r.backend, solvers::Backend::kCeres);
  EXPECT_EQ(r.ipopt.integer_options.at("max_iter"), 17);
  // Unset optionals stay unset.
  const GapOptions d = GapOptionsFromJson(ToJson(GapOptions{}));
  EXPECT_FALSE(d.seed.has_value());
  EXPECT_FALSE(d.enforce_speed_limits.has_value());
  EXPECT_FALSE(d.deadline_s.has_value());
  nlohmann::json bad = j;
  bad["riccati"].erase("tol");
  try {
    GapOptionsFromJson(bad);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("riccati.tol"), std::string::npos) << e.what();
  }
}

// The library contract of sharding: three shards' solves, concluded, give ComputeOptimalityGap's
// result bit for bit (paper-sim, H = 0.2 s, two perturbed starts, the Ipopt check on).
TEST(GapShard, ThreeShardsConcludeToTheUnshardedGap) {
  const scenarios::Scenario s =
      scenarios::LoadScenario(std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml");
  GapOptions o;
  o.horizon_s = 0.2;
  o.controllers = {"clik"};
  o.multi_start.perturbed_starts = 2;
  const GapResult whole = ComputeOptimalityGap(s, o);
  ASSERT_TRUE(whole.multi_start && whole.optimum_converged());
  std::vector<SolvedStart> solved;
  for (int i : {2, 0, 1}) {
    GapShard g = ComputeGapShard(s, o, StartShard{i, 3});
    EXPECT_EQ(g.start_names.size(), whole.multi_start->starts.size());
    for (SolvedStart& st : g.solves.solved) {
      // Through the file's encoding, as gap-merge reads it.
      solved.push_back(SolvedStartFromJson(nlohmann::json::parse(ToJson(st).dump())));
    }
  }
  std::sort(solved.begin(), solved.end(),
            [](const SolvedStart& a, const SolvedStart& b) { return a.index < b.index; });
  std::vector<SolvedStart> missing(solved.begin(), solved.end() - 1);
  EXPECT_THROW(ConcludeOptimalityGap(s, o, missing, 1), std::invalid_argument);
  std::vector<SolvedStart> renamed = solved;
  renamed[1].outcome.name = "zero";
  EXPECT_THROW(ConcludeOptimalityGap(s, o, renamed, 1), std::invalid_argument);

  const GapResult merged = ConcludeOptimalityGap(s, o, std::move(solved), 1);
  ASSERT_TRUE(merged.multi_start);
  EXPECT_EQ(Bits(merged.optimum.cost), Bits(whole.optimum.cost));
  EXPECT_TRUE(SameBits(merged.optimum.solution.u, whole.optimum.solution.u));
  EXPECT_TRUE(SameBits(merged.optimum.solution.q, whole.optimum.solution.q));
  EXPECT_EQ(merged.initial_guess, whole.initial_guess);
  EXPECT_EQ(merged.multi_start->best, whole.multi_start->best);
  ASSERT_EQ(merged.multi_start->optima.size(), whole.multi_start->optima.size());
  for (size_t i = 0; i < merged.multi_start->optima.size(); ++i) {
    EXPECT_EQ(Bits(merged.multi_start->optima[i].cost), Bits(whole.multi_start->optima[i].cost));
    EXPECT_EQ(merged.multi_start->optima[i].count, whole.multi_start->optima[i].count);
  }
  for (size_t i = 0; i < merged.multi_start->starts.size(); ++i) {
    EXPECT_EQ(merged.multi_start->starts[i].optimum, whole.multi_start->starts[i].optimum);
  }
  ASSERT_TRUE(merged.ipopt_check && whole.ipopt_check);
  EXPECT_EQ(Bits(merged.ipopt_check->cost), Bits(whole.ipopt_check->cost));
  ASSERT_EQ(merged.controllers.size(), 1u);
  EXPECT_EQ(Bits(merged.controllers[0].relative_gap), Bits(whole.controllers[0].relative_gap));

  GapOptions single = o;
  single.initial_guess = GapInitialGuess::kZero;
  EXPECT_THROW(ComputeGapShard(s, single, StartShard{0, 2}), std::invalid_argument);
  EXPECT_THROW(ComputeGapShard(s, o, StartShard{3, 3}), std::invalid_argument);
}

}  // namespace
}  // namespace lyapac::verify
