#!/usr/bin/env bash
# The load run: the whole test suite N times in a row (ctest -j2) and the loopback label M
# times in a row, each while H CPU-bound hogs run, on the built Release tree. Every test must
# pass every time: a test that fails here depends on the scheduler. Each run's line ends with
# the load averages (1, 5, 15 min) at its end, so a quoted run shows the load it ran under.
# Usage: scripts/stress-test.sh [--suite N] [--loopback M] [--hogs H] [--build]
# (defaults 10, 20, 2; --build runs scripts/build.sh release first). Exit status: the number
# of failed runs (0 = all passed). Logs: build/stress/<kind>-<i>.log.
set -uo pipefail
cd "$(dirname "$0")/.."
suite=10
loopback=20
hogs=2
build=0
while [ $# -gt 0 ]; do
  case "$1" in
    --suite) suite="$2"; shift 2 ;;
    --loopback) loopback="$2"; shift 2 ;;
    --hogs) hogs="$2"; shift 2 ;;
    --build) build=1; shift ;;
    *) echo "stress-test.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
if [ "$build" = 1 ]; then bash scripts/build.sh release || exit 2; fi
if [ ! -f build/release/CTestTestfile.cmake ]; then
  echo "stress-test.sh: no built tree in build/release (run with --build)" >&2
  exit 2
fi
mkdir -p build/stress
pids=()
stop_hogs() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; }
trap stop_hogs EXIT
for ((h = 0; h < hogs; h++)); do
  (while :; do :; done) &
  pids+=($!)
done
echo "stress-test: $hogs CPU hogs on $(nproc) cores; suite x$suite, loopback x$loopback"
failed=0
run() {  # kind index ctest-args...
  local kind="$1" i="$2"
  shift 2
  local log="build/stress/$kind-$i.log" t0=$SECONDS
  if ctest --test-dir build/release -j2 --output-on-failure "$@" >"$log" 2>&1; then
    echo "stress-test: $kind run $i passed ($((SECONDS - t0)) s, load $(cut -d' ' -f1-3 /proc/loadavg)): $(grep -E 'tests passed' "$log")"
  else
    failed=$((failed + 1))
    echo "stress-test: $kind run $i FAILED ($((SECONDS - t0)) s, load $(cut -d' ' -f1-3 /proc/loadavg)), log $log:"
    sed -n '/The following tests FAILED/,$p' "$log" | grep -E '^\s+[0-9]+ - ' || tail -5 "$log"
  fi
}
for ((i = 1; i <= suite; i++)); do run suite "$i"; done
for ((i = 1; i <= loopback; i++)); do run loopback "$i" -L loopback; done
echo "stress-test: $failed failed run(s) of $((suite + loopback))"
exit "$failed"
