// Throughput of the verification sweep (samples/s) with 1 and 2 threads, per scenario and
// cost-to-go estimate, and the cost of one ground-truth cost-to-go pair. The state (scenario,
// constants) is built outside the timed loop; a correctness check after the loop compares against a
// single-threaded run.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "controller/trajectory.h"
#include "scenarios/scenario.h"
#include "verify/constants.h"
#include "verify/lyapunov.h"
#include "verify/sweep.h"

namespace {
using namespace lyapac;

struct Fixture {
  scenarios::Scenario scenario;
  lyapunov::DesignConstants constants;
};

const Fixture& GetFixture(int which) {
  static Fixture f[2];
  static bool ready[2] = {false, false};
  if (!ready[which]) {
    const std::string path =
        std::string(LYAPAC_SOURCE_DIR) +
        (which == 0 ? "/scenarios/paper-sim.yaml" : "/scenarios/paper-experiment.yaml");
    f[which].scenario = scenarios::LoadScenario(path);
    verify::ConstantsOptions co;
    co.jacobian_samples = 2000;
    co.fit_duration_s = 2.0;
    f[which].constants = verify::ComputeDesignConstants(f[which].scenario, co);
    ready[which] = true;
  }
  return f[which];
}

// Args: scenario (0 paper-sim, 1 paper-experiment), cost-to-go (0 rollout N=100, 1 bellman),
// threads.
void BM_VerifySweep(benchmark::State& state) {
  const Fixture& f = GetFixture(static_cast<int>(state.range(0)));
  verify::SweepOptions o;
  o.samples_per_sampler = 512;
  o.samplers = {verify::SamplerKind::kUniform};
  o.lyapunov.cost_to_go =
      state.range(1) == 0 ? lyapunov::CostToGo::kRollout : lyapunov::CostToGo::kBellman;
  o.threads = static_cast<int>(state.range(2));
  std::vector<verify::SampleRecord> records;
  for (auto _ : state) {
    records = verify::RunSweep(f.scenario, f.constants, o);
    benchmark::DoNotOptimize(records.data());
  }
  state.SetItemsProcessed(state.iterations() * o.samples_per_sampler);
  // Correctness: the multi-threaded records equal a single-threaded run.
  verify::SweepOptions one = o;
  one.threads = 1;
  const auto ref = verify::RunSweep(f.scenario, f.constants, one);
  for (size_t i = 0; i < ref.size(); ++i) {
    if (ref[i].dL != records[i].dL && !(std::isnan(ref[i].dL) && std::isnan(records[i].dL))) {
      state.SkipWithError("threaded sweep differs from the single-threaded one");
      return;
    }
  }
}
BENCHMARK(BM_VerifySweep)
    ->ArgNames({"scenario", "cost_to_go", "threads"})
    ->ArgsProduct({{0, 1}, {0, 1}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
// One ground-truth cost-to-go pair (CostToGo::kGroundTruth: J(k) and J(k+1), two Riccati
// solves, solvers/riccati_solver.h) at a fixed state of paper-sim whose x_d(k) is reachable;
// Args: horizon N [steps], starts per problem (LyapunovOptions::ground_truth_starts). items/s is
// states per second on one thread.
void BM_GroundTruthCostToGo(benchmark::State& state) {
  const Fixture& f = GetFixture(0);
  const int N = static_cast<int>(state.range(0));
  const verify::GroundTruthCostToGo gt(f.scenario, N, 1e-10, 0.0, static_cast<int>(state.range(1)));
  const double T = f.scenario.common.sample_time_s;
  // The scenario's own start on its reference, one step of the feed-forward later.
  const auto ref = controller::MakeTrajectory(f.scenario.reference);
  const Vector6d q = f.scenario.q0;
  const Vector3d x_d = ref->Position(0.0);
  const Vector6d u = Vector6d::Constant(0.1);
  const Vector6d q_next = q + T * u;
  verify::GroundTruthCostToGo::Result r;
  bool ok = true;
  for (auto _ : state) {
    ok = gt.Compute(q, x_d, 0.0, q_next, u, &r) && ok;
    benchmark::DoNotOptimize(r.J_k);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["solver_iterations"] = r.iterations;
  // Correctness: both solves converged and the dynamic-programming inequality
  // V_N(k) ≤ ψ̃(k) + V_N(k+1) holds to the solves' accuracy.
  if (!ok) {
    state.SkipWithError("a ground-truth solve failed");
  } else if (r.J_k1 - r.J_k + r.psi < -1e-8 * std::max(1.0, r.J_k)) {
    state.SkipWithError("Bellman slack negative: J(k) > psi(k) + J(k+1)");
  }
}
BENCHMARK(BM_GroundTruthCostToGo)
    ->ArgNames({"horizon", "starts"})
    ->ArgsProduct({{25, 100}, {1, 2, 3}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
// The ground-truth sweep (CostToGo::kGroundTruth, N = 100 steps) over 128 uniform samples of
// paper-sim. Args: threads (1, 2); spot checks (0: none, 1: the default Ipopt spot-check
// fraction, LyapunovOptions::ground_truth_spot_check_fraction); starts per problem (1, 2 the
// default, 3: LyapunovOptions::ground_truth_starts). Counter solved_states_per_s:
// states whose two solves converged per second of wall time (unreachable states, with no IK
// path for the feed-forward, are cheap and not counted); the CPU column is the process's (both
// threads), so CPU time / solved_states is the CPU cost of one state.
void BM_GroundTruthSweep(benchmark::State& state) {
  const Fixture& f = GetFixture(0);
  verify::SweepOptions o;
  o.samples_per_sampler = 128;
  o.samplers = {verify::SamplerKind::kUniform};
  o.lyapunov.cost_to_go = lyapunov::CostToGo::kGroundTruth;
  o.lyapunov.horizon_steps = 100;
  o.threads = static_cast<int>(state.range(0));
  if (state.range(1) == 0) o.lyapunov.ground_truth_spot_check_fraction = 0.0;
  o.lyapunov.ground_truth_starts = static_cast<int>(state.range(2));
  std::vector<verify::SampleRecord> records;
  for (auto _ : state) {
    records = verify::RunSweep(f.scenario, f.constants, o);
    benchmark::DoNotOptimize(records.data());
  }
  const auto solved = std::count_if(records.begin(), records.end(),
                                    [](const verify::SampleRecord& r) { return r.ok; });
  std::int64_t checked = 0;
  double max_rel = 0.0;
  for (const auto& r : records) {
    if (!r.spot_checked) continue;
    ++checked;
    max_rel = std::max(max_rel, r.spot_rel_diff);
  }
  state.counters["solved_states"] = static_cast<double>(solved);
  state.counters["solved_states_per_s"] = benchmark::Counter(
      static_cast<double>(solved), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["spot_checked"] = static_cast<double>(checked);
  state.counters["spot_max_rel_cost_diff"] = max_rel;
  if (solved == 0) state.SkipWithError("no state solved");
  // Correctness: every spot check agreed with Ipopt (the solver tests' 1e-8).
  if (max_rel > 1e-8) state.SkipWithError("an Ipopt spot check differs by more than 1e-8");
}
BENCHMARK(BM_GroundTruthSweep)
    ->ArgNames({"threads", "spot_checks", "starts"})
    ->Args({1, 0, 1})
    ->Args({2, 0, 1})
    ->Args({1, 0, 2})
    ->Args({2, 0, 2})
    ->Args({2, 1, 2})
    ->Args({1, 0, 3})
    ->Args({2, 0, 3})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
}  // namespace

BENCHMARK_MAIN();
