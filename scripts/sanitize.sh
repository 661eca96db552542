#!/usr/bin/env bash
# The sanitizer legs: builds lyapac with ASan + UBSan (build/asan) or TSan (build/tsan) and
# runs the tests there. asan: the whole suite (but the install test, the benchmarks' smoke
# runs, the kill tests and the heavy numeric sweeps named below), built with clang, so that the
# tree also builds the real libFuzzer targets and runs their seeded ctest runs. tsan: the threaded parts, the verification sweep and
# shards, ur-sim, run-ur and every loopback test, built with GCC.
# Usage: scripts/sanitize.sh asan|tsan. Exit status non-zero if a build or a test fails.
set -euo pipefail
cd "$(dirname "$0")/.."
kind="${1:?usage: scripts/sanitize.sh asan|tsan}"
jobs="${LYAPAC_BUILD_JOBS:-$(nproc)}"
tjobs="${LYAPAC_TEST_JOBS:-$(nproc)}"
compiler=()
case "$kind" in
  asan)
    flags="address,undefined"
    # clang: the heaviest test file compiles 1.4x faster with clang 14 than with GCC 12 under
    # these sanitizers (52.7 s against 73.6 s), and a clang tree builds the libFuzzer targets.
    cxx="$(command -v clang++ || command -v clang++-14 || true)"
    cc="$(command -v clang || command -v clang-14 || true)"
    if [ -z "$cxx" ] || [ -z "$cc" ]; then
      echo "sanitize.sh: clang not found; install the Debian packages clang and libclang-rt-14-dev" >&2
      exit 2
    fi
    compiler=(-DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_C_COMPILER="$cc")
    # Leak checking stays on; abort on the first report, with the stack.
    export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:strict_string_checks=1"
    export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
    # The kill tests (label kill) SIGKILL the CLI at random moments to check that a run
    # directory is the old run or the new one: what they test is rename atomicity, which ASan
    # does not instrument, and the report kill test alone took 152 s of this leg (the release
    # leg runs them; the report's code runs here in reports.quick_report).
    # Also left to the release leg: numeric sweeps that repeat, many times over, code the other
    # tests run here once (10^6 filter states; 200-start and sharded multi-starts; training's
    # quality and its thread determinism; the report section without weights, whose code the
    # section with weights runs too). Under ASan at -O1 they ran 14-47x slower than in Release
    # (341 s of test time in all), because the solvers' dynamic-size Eigen code allocates per
    # step and is not inlined at -O1.
    heavy='FilterWire\.|MultiStartCoverage\.|GroundTruthCostToGo\.MoreStartsNeverRaiseTheCostToGo$'
    heavy+='|Train\.TheCorrectionLowersTheGap|Train\.DeterministicBySeedOnAnyNumberOfThreads$'
    heavy+='|CertifiedSection\.ShowsTheAblationAndTheCertificateItIsGiven$'
    heavy+='|GapMergeCli\.ThreeShardsMergeToTheUnshardedGapJson$'
    selections=("-LE install|bench-smoke|kill -E $heavy")
    ;;
  tsan)
    flags="thread"
    export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1"
    # Every loopback test (ur-sim, run-ur, the loop, the clients), then the other threaded
    # tests by name (the verification sweep, shards, the parallel certificate).
    selections=("-L loopback" "-LE loopback -R Sweep|Shard|Thread|Parallel|Certify")
    ;;
  *) echo "sanitize.sh: expected asan or tsan, got '$kind'" >&2; exit 2 ;;
esac
# -O1 -g1 (line tables): what the sanitizers' documentation recommends, and about half the
# compile time of -O2 -g on this code.
cmake -S . -B "build/$kind" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "${compiler[@]}" \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DLYAPAC_SANITIZE="$flags" -DLYAPAC_BUILD_BENCHMARKS=OFF >/dev/null
if [ "$kind" = tsan ]; then
  # Only the targets of the selected tests (and the CLI they run), listed at configure time.
  mapfile -t targets < build/tsan/tsan_test_targets.txt
  cmake --build "build/$kind" -j "$jobs" --target lyapac "${targets[@]}"
else
  cmake --build "build/$kind" -j "$jobs"
fi
status=0
for selection in "${selections[@]}"; do
  # shellcheck disable=SC2086 # the selection is a list of ctest options
  ctest --test-dir "build/$kind" --output-on-failure -j "$tjobs" $selection || status=1
done
exit "$status"
