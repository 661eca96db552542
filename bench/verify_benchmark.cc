// Throughput of the verification sweep (samples/s) with 1 and 2 threads, per scenario and
// cost-to-go estimate. The state (scenario, constants) is built outside the timed loop; a
// correctness check after the loop compares against a single-threaded run.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "scenarios/scenario.h"
#include "verify/constants.h"
#include "verify/sweep.h"

namespace {
using namespace lyapac;

struct Fixture {
  scenarios::Scenario scenario;
  verify::DesignConstants constants;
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
      state.range(1) == 0 ? verify::CostToGo::kRollout : verify::CostToGo::kBellman;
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
}  // namespace

BENCHMARK_MAIN();
