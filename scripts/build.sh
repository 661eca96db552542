#!/usr/bin/env bash
# Configures and builds lyapac. Usage: scripts/build.sh [release|debug] (default release).
# Release goes to build/release, Debug to build/debug.
set -euo pipefail
cd "$(dirname "$0")/.."
kind="${1:-release}"
case "$kind" in
  release) type=Release ;;
  debug) type=Debug ;;
  *) echo "build.sh: expected release or debug, got '$kind'" >&2; exit 2 ;;
esac
jobs="${LYAPAC_BUILD_JOBS:-$(nproc)}"
cmake -S . -B "build/$kind" -G Ninja -DCMAKE_BUILD_TYPE="$type" ${LYAPAC_CMAKE_ARGS:-}
shift || true
cmake --build "build/$kind" -j "$jobs" "$@"
