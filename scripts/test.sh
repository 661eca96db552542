#!/usr/bin/env bash
# Installs what is missing, builds and runs the tests with ctest, in legs:
#   release  the whole suite, Release (build/release)
#   alloc    the allocation tests (label alloc) in a Debug tree without debug info (build/alloc)
#   tsan     the threaded parts with TSan (build/tsan, scripts/sanitize.sh)
#   asan     the whole suite with ASan + UBSan (build/asan, scripts/sanitize.sh)
# LYAPAC_TEST_LEGS selects legs. The default, "release alloc tsan asan", is what CI runs
# (README, "Checks on the tree itself", has what each leg costs on a fresh 2-core machine).
# Every leg runs even if an earlier one failed; the exit status is non-zero if any failed, and
# the last lines name them.
set -euo pipefail
cd "$(dirname "$0")/.."
legs="${LYAPAC_TEST_LEGS:-release alloc tsan asan}"
for leg in $legs; do
  case "$leg" in release | alloc | asan | tsan) ;; *)
    echo "test.sh: LYAPAC_TEST_LEGS: unknown leg '$leg' (release, alloc, asan, tsan)" >&2
    exit 2
    ;;
  esac
done
bash scripts/install-deps.sh
jobs="${LYAPAC_TEST_JOBS:-$(nproc)}"

# (The legs run in an || list, where set -e does not apply: each chains its steps with &&.)
# With the asan leg selected, the Release suite leaves out fuzz.libfuzzer, which builds and runs
# the libFuzzer targets in a clang tree of their own (build/fuzz): the asan leg's clang tree
# builds the same targets and runs them with the same seed, run count and corpus.
release_leg() {
  local skip=()
  case " $legs " in *" asan "*) skip=(-E '^fuzz\.libfuzzer$') ;; esac
  bash scripts/build.sh release &&
    ctest --test-dir build/release --output-on-failure -j "$jobs" "${skip[@]}"
}

# The allocation guard relies on EIGEN_RUNTIME_NO_MALLOC, which Eigen only checks with
# assertions on: a Debug tree of its own (build/alloc, so that a developer's build/debug keeps
# its flags) builds and runs the tests labelled 'alloc'. It is compiled -O0 without -g: nobody
# debugs in it, and debug info was 22 % of its compile time (lyapunov_filter.cc: 21.6 s with
# -g, 16.8 s without). The list of its targets comes from a configured Release tree.
alloc_leg() {
  if [ ! -f build/release/alloc_test_targets.txt ]; then
    cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release ${LYAPAC_CMAKE_ARGS:-} \
      >/dev/null || return 1
  fi
  local targets
  mapfile -t targets < build/release/alloc_test_targets.txt
  [ ${#targets[@]} -gt 0 ] || { echo "test.sh: no allocation test targets" >&2; return 1; }
  cmake -S . -B build/alloc -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG=-O0 \
    -DCMAKE_C_FLAGS_DEBUG=-O0 ${LYAPAC_CMAKE_ARGS:-} >/dev/null &&
    cmake --build build/alloc -j "${LYAPAC_BUILD_JOBS:-$(nproc)}" --target "${targets[@]}" &&
    ctest --test-dir build/alloc --output-on-failure -L alloc
}

failed=()
for leg in $legs; do
  start=$(date +%s)
  echo "test.sh: leg $leg"
  status=0
  case "$leg" in
    release) release_leg || status=$? ;;
    alloc) alloc_leg || status=$? ;;
    asan | tsan) bash scripts/sanitize.sh "$leg" || status=$? ;;
  esac
  echo "test.sh: leg $leg $([ "$status" = 0 ] && echo passed || echo FAILED) in $(($(date +%s) - start)) s"
  [ "$status" = 0 ] || failed+=("$leg")
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "test.sh: failed legs: ${failed[*]}" >&2
  exit 1
fi
echo "test.sh: all legs passed ($legs)"
