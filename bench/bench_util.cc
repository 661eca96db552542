#include "bench/bench_util.h"

#include <cmath>
#include <cstdio>
#include <deque>
#include <sstream>

#include "lyapac_git_revision.h"

namespace lyapac::bench {
namespace {
int g_failed_checks = 0;
// SkipWithError keeps the pointer it is given: the messages live here until exit.
std::deque<std::string>& Messages() {
  static std::deque<std::string> messages;
  return messages;
}
}  // namespace

void FailCheck(benchmark::State& state, const std::string& what) {
  ++g_failed_checks;
  Messages().push_back("correctness check failed: " + what);
  std::fprintf(stderr, "%s\n", Messages().back().c_str());
  if (!state.error_occurred()) state.SkipWithError(Messages().back().c_str());
}

bool CheckAtMost(benchmark::State& state, const std::string& what, double err, double tol) {
  if (err <= tol) return true;
  std::ostringstream os;
  os.precision(3);
  os << what << ": error " << err << " > tolerance " << tol;
  FailCheck(state, os.str());
  return false;
}

void SetFlops(benchmark::State& state, double flops_per_call) {
  state.counters["flops"] = benchmark::Counter(flops_per_call);
  state.counters["FLOP/s"] =
      benchmark::Counter(flops_per_call, benchmark::Counter::kIsIterationInvariantRate);
}

int Main(int argc, char** argv) {
  benchmark::AddCustomContext("lyapac_git_revision", LYAPAC_GIT_REVISION);
  benchmark::AddCustomContext("lyapac_build_type", LYAPAC_BENCH_BUILD_TYPE);
  benchmark::AddCustomContext("lyapac_compiler", LYAPAC_BENCH_COMPILER);
  benchmark::AddCustomContext("lyapac_cxx_flags", LYAPAC_BENCH_CXX_FLAGS);
  benchmark::AddCustomContext("eigen_simd", Eigen::SimdInstructionSetsInUse());
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  const size_t ran = benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (ran == 0) {
    std::fprintf(stderr, "no benchmark matched the filter\n");
    return 1;
  }
  if (g_failed_checks > 0) {
    std::fprintf(stderr, "%d correctness check(s) failed\n", g_failed_checks);
    return 1;
  }
  return 0;
}

}  // namespace lyapac::bench
