#!/usr/bin/env bash
# Open-ended fuzzing, separate from ctest's deterministic runs: runs one libFuzzer target
# (rtde, script, primary, dashboard, scenario) on a corpus that grows in build/fuzz/explore_<target>
# (seeded with the committed corpus), for SECONDS or RUNS, and prints the final statistics.
# A crash leaves crash-* in build/fuzz/findings_<target>: add it to tests/fuzz/corpus/<target>
# (and a regression test). --merge writes a minimised union of the committed and the grown
# corpus back into tests/fuzz/corpus/<target> (libFuzzer -merge=1). --fork J runs libFuzzer's
# fork mode with J worker processes (one per core): each job is a fresh process on a slice of
# the corpus, and -runs counts the executions of all jobs, checked when a job ends (a fast
# target overshoots it: --runs 20000 ran 587793 dashboard inputs). One long-lived scenario_fuzzer
# process falls from ~3300 to ~1000 exec/s within 30 min (measured at stop 24), so long runs of
# the slow targets want it. The final statistics are then the parent's last "#N: cov:" line.
# Usage: scripts/fuzz-explore.sh TARGET [--seconds S | --runs N] [--fork J] [--merge]
set -euo pipefail
cd "$(dirname "$0")/.."
target="${1:?usage: scripts/fuzz-explore.sh rtde|script|primary|dashboard|scenario [--seconds S|--runs N] [--fork J] [--merge]}"
shift
case "$target" in rtde | script | primary | dashboard | scenario) ;; *)
  echo "fuzz-explore.sh: unknown target '$target' (rtde, script, primary, dashboard, scenario)" >&2
  exit 2
  ;;
esac
limit=(-max_total_time=600)
merge=0
fork=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) limit=(-max_total_time="$2"); shift 2 ;;
    --runs) limit=(-runs="$2"); shift 2 ;;
    --fork)
      case "${2:-}" in '' | *[!0-9]* | 0)
        echo "fuzz-explore.sh: --fork needs a positive job count, got '${2:-}'" >&2
        exit 2
        ;;
      esac
      fork=(-fork="$2"); shift 2 ;;
    --merge) merge=1; shift ;;
    *) echo "fuzz-explore.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
bash scripts/fuzz.sh 1 >/dev/null  # builds build/fuzz (one iteration per target as a check)
fuzzer="build/fuzz/tests/fuzz/${target}_fuzzer"
grown="build/fuzz/explore_${target}"
findings="build/fuzz/findings_${target}"
mkdir -p "$grown" "$findings"
"$fuzzer" -seed="${LYAPAC_FUZZ_SEED:-0}" "${limit[@]}" "${fork[@]}" -timeout=10 -max_len=4100 \
  -print_final_stats=1 -artifact_prefix="$findings/" "$grown" "tests/fuzz/corpus/$target"
if [ "$merge" = 1 ]; then
  merged="build/fuzz/merged_${target}"
  rm -rf "$merged" && mkdir -p "$merged"
  "$fuzzer" -merge=1 -max_len=4100 "$merged" "tests/fuzz/corpus/$target" "$grown"
  rm -rf "tests/fuzz/corpus/$target"
  mv "$merged" "tests/fuzz/corpus/$target"
  echo "fuzz-explore.sh: tests/fuzz/corpus/$target now holds $(ls "tests/fuzz/corpus/$target" | wc -l) inputs"
fi
