#!/usr/bin/env bash
# Reference outputs for refactorings that must not change behaviour (issue 11).
#   scripts/reference-outputs.sh record DIR [LYAPAC]   writes the outputs of LYAPAC
#                                                       (default build/release/cli/lyapac) to DIR
#   scripts/reference-outputs.sh compare A B           exit 0 iff A and B agree byte for byte
#                                                       apart from git revision and timings
# Recorded: `simulate` steps.csv and summary.json for every controller of both paper scenarios,
# `verify --samples 20000 --seed 7` verify.json of both, `gap --horizon-s 1` gap.json of
# paper-sim, `report --quick` report.json of paper-sim.
# Ignored when comparing: the JSON keys git_revision, wall/solve/elapsed times, throughput
# and the report's timing blocks (all listed in normalise() below), nothing else.
set -euo pipefail
cd "$(dirname "$0")/.."

record() {
  local out="$1" L="${2:-build/release/cli/lyapac}"
  [ -x "$L" ] || { echo "reference-outputs: no lyapac binary at $L" >&2; exit 2; }
  rm -rf "$out.tmp"; mkdir -p "$out.tmp"
  local tmp; tmp=$(mktemp -d)
  for sc in paper-sim paper-experiment; do
    local ctls
    ctls=$(sed -n 's/^controllers: *\[\(.*\)\].*/\1/p' "scenarios/$sc.yaml" | tr -d ' ' | tr ',' ' ')
    for c in ac $ctls; do
      "$L" simulate "scenarios/$sc.yaml" --controller "$c" --out "$tmp/sim-$sc-$c" >/dev/null
      mkdir -p "$out.tmp/simulate/$sc/$c"
      cp "$tmp/sim-$sc-$c/steps.csv" "$tmp/sim-$sc-$c/summary.json" "$out.tmp/simulate/$sc/$c/"
    done
    "$L" verify "scenarios/$sc.yaml" --samples 20000 --seed 7 --threads 2 --quiet \
      --out "$tmp/verify-$sc" >/dev/null
    mkdir -p "$out.tmp/verify/$sc"
    cp "$tmp/verify-$sc/verify.json" "$out.tmp/verify/$sc/"
  done
  "$L" gap scenarios/paper-sim.yaml --horizon-s 1 --out "$tmp/gap" >/dev/null
  mkdir -p "$out.tmp/gap"; cp "$tmp/gap/gap.json" "$out.tmp/gap/"
  "$L" report scenarios/paper-sim.yaml --quick --no-screenshot --out "$tmp/report" >/dev/null
  mkdir -p "$out.tmp/report"; cp "$tmp/report/report.json" "$out.tmp/report/"
  rm -rf "$tmp" "$out"; mv "$out.tmp" "$out"
  echo "reference-outputs: recorded $(find "$out" -type f | wc -l) files in $out"
}

# Prints a file with the revision and timing values blanked (JSON via jq, CSV as is).
normalise() {
  case "$1" in
    *.json)
      jq -S 'walk(if type == "object" then with_entries(
               if (.key | test("^(git_revision|wall_time_s|elapsed_s|solve_time_s|time_s_total|timing|timings|samples_per_s|throughput|seconds|duration_wall_s|created_at|date)$"))
               then .value = "<ignored>" else . end) else . end)' "$1" ;;
    *) cat "$1" ;;
  esac
}

compare() {
  local a="$1" b="$2" bad=0 n=0
  while IFS= read -r f; do
    n=$((n + 1))
    if [ ! -f "$b/$f" ]; then echo "missing in $b: $f"; bad=1; continue; fi
    if ! cmp -s <(normalise "$a/$f") <(normalise "$b/$f"); then
      echo "differs: $f"; diff <(normalise "$a/$f") <(normalise "$b/$f") | head -n 10; bad=1
    fi
  done < <(cd "$a" && find . -type f | sort)
  if [ "$bad" -ne 0 ]; then echo "reference-outputs: $a and $b differ"; exit 1; fi
  echo "reference-outputs: $n files identical apart from git revision and timings"
}

case "${1:-}" in
  record) shift; record "$@" ;;
  compare) shift; compare "$@" ;;
  *) sed -n '2,12p' "$0" >&2; exit 2 ;;
esac
