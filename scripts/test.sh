#!/usr/bin/env bash
# Installs what is missing, builds (Release, plus the Debug allocation tests) and runs every
# test with ctest. Exit status is non-zero if anything fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh release
jobs="${LYAPAC_TEST_JOBS:-$(nproc)}"
ctest --test-dir build/release --output-on-failure -j "$jobs"
# The allocation guard relies on EIGEN_RUNTIME_NO_MALLOC, which Eigen only checks with
# assertions on: the Debug tree builds and runs the tests labelled 'alloc'.
if [ -f build/release/alloc_test_targets.txt ] && [ -s build/release/alloc_test_targets.txt ]; then
  bash scripts/build.sh debug $(sed 's/^/--target /' build/release/alloc_test_targets.txt | tr '\n' ' ')
  ctest --test-dir build/debug --output-on-failure -L alloc
fi
