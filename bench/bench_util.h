#pragma once
/// Helpers shared by the benchmark programs: relative errors, correctness checks that make the
/// program exit non-zero, the flops counter and the common main().

#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <algorithm>
#include <string>

namespace lyapac::bench {

/// ‖a − b‖_F / max(‖b‖_F, 1e-300): the relative error used by every check.
template <typename DerivedA, typename DerivedB>
double RelativeError(const Eigen::MatrixBase<DerivedA>& a, const Eigen::MatrixBase<DerivedB>& b) {
  return (a - b).norm() / std::max(b.norm(), 1e-300);
}

/// Records a failed correctness check: the benchmark is reported as an error
/// (state.SkipWithError) and the program exits non-zero. Call after the timed loop.
void FailCheck(benchmark::State& state, const std::string& what);

/// Checks err ≤ tol (NaN fails); on failure calls FailCheck with what, err and tol.
/// Returns whether the check passed.
bool CheckAtMost(benchmark::State& state, const std::string& what, double err, double tol);

/// Reports the nominal floating-point operations of one call: counter "flops" (per call, the
/// renderer divides by the time) and "FLOP/s" (a rate, for the console).
void SetFlops(benchmark::State& state, double flops_per_call);

/// The common main: adds the build flags, git revision and Eigen SIMD sets to the JSON
/// context, runs the selected benchmarks and returns non-zero when a check failed or the filter
/// matched nothing.
int Main(int argc, char** argv);

}  // namespace lyapac::bench
