#!/usr/bin/env bash
# Reference outputs for refactorings that must not change behaviour (issue 11).
#   scripts/reference-outputs.sh record DIR [LYAPAC]   writes the outputs of LYAPAC
#                                                       (default build/release/cli/lyapac) to DIR
#   scripts/reference-outputs.sh compare A B           exit 0 iff A and B agree byte for byte
#                                                       apart from git revision and timings
# Recorded: `simulate` steps.csv and summary.json for every controller of both paper scenarios,
# `verify --samples 20000 --seed 7` verify.json of both, `gap --horizon-s 1` gap.json of
# paper-sim, `report --quick` report.json of paper-sim, `certify` certificate.json of both paper
# scenarios (and of paper-experiment at T = 8 ms, ρ_b = 2 mm, README's 125 Hz set-up), and the
# summary.json of a 3 s `run-ur` of ac-certified with that certificate against
# `ur-sim --lockstep` (UR10, 125 Hz; steps.csv is left out: its latency columns are wall time).
# Ignored when comparing: the JSON keys git_revision, wall/solve/elapsed times, throughput
# and the report's timing blocks, and in run-ur's summary what the wall clock decides (all
# listed in normalise() below), nothing else.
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
  record_certify_and_run_ur "$out.tmp" "$L" "$tmp"
  rm -rf "$tmp" "$out"; mv "$out.tmp" "$out"
  echo "reference-outputs: recorded $(find "$out" -type f | wc -l) files in $out"
}

# certify of both paper scenarios and of README's 125 Hz set-up, then run-ur with that certificate.
record_certify_and_run_ur() {
  local out="$1" L="$2" tmp="$3" set125=(--set sample_time_s=0.008 --set ac_certified.ball_radius_m=2e-3)
  mkdir -p "$out/certify"
  for sc in paper-sim paper-experiment; do
    "$L" certify "scenarios/$sc.yaml" --threads 2 --out "$tmp/cert-$sc" >/dev/null
    cp "$tmp/cert-$sc/certificate.json" "$out/certify/$sc.json"
  done
  "$L" certify scenarios/paper-experiment.yaml "${set125[@]}" --threads 2 --out "$tmp/cert-125" \
    >/dev/null
  cp "$tmp/cert-125/certificate.json" "$out/certify/paper-experiment-125hz.json"
  cli="$L"
  # shellcheck source=scripts/ur-sim-lib.sh
  source scripts/ur-sim-lib.sh
  ur_sim_start "$tmp/ur-sim.log" --model ur10 --rate 125 --q0 2.0943951023931953,0,0,0,0,0 --lockstep
  local status=0
  "$L" run-ur scenarios/paper-experiment.yaml --robot 127.0.0.1 --rtde-port "$RTDE" \
    --script-port "$SCRIPT" --rate 125 --duration-s 3 --watchdog-periods 60 --no-realtime \
    --set controller=ac-certified --set ac_certified.ball_radius_m=2e-3 \
    --certificate "$tmp/cert-125/certificate.json" --out "$tmp/run-ur" >/dev/null 2>&1 || status=$?
  ur_sim_stop
  [ "$status" = 0 ] || { echo "reference-outputs: run-ur exited $status" >&2; exit 1; }
  mkdir -p "$out/run-ur"; cp "$tmp/run-ur/summary.json" "$out/run-ur/"
}

# Prints a file with the revision and timing values blanked (JSON via jq, CSV as is).
# run-ur's summary.json also ignores what the wall clock and the OS decide on a lockstep run:
# latencies, the longest period, the start-up constants' compute time, ports and the
# certificate's (temporary) path.
normalise() {
  local keys='git_revision|wall_time_s|elapsed_s|solve_time_s|time_s_total|timing|timings|samples_per_s|throughput|speedup|seconds|duration_wall_s|created_at|date'
  case "$1" in */run-ur/summary.json)
    keys+='|latency_max_ms|latency_p50_ms|latency_p99_ms|period_max_ms|constants_compute_s|rtde_port|script_port|path' ;;
  esac
  case "$1" in
    *.json)
      jq -S --arg re "^($keys)\$" 'walk(if type == "object" then with_entries(
               if (.key | test($re)) then .value = "<ignored>" else . end) else . end)' "$1" ;;
    *) cat "$1" ;;
  esac
}

compare() {
  local a="$1" b="$2" bad=0 n=0
  while IFS= read -r f; do
    n=$((n + 1))
    if [ ! -f "$b/$f" ]; then echo "missing in $b: $f"; bad=1; continue; fi
    if ! cmp -s <(normalise "$a/$f") <(normalise "$b/$f"); then
      echo "differs: $f"; diff <(normalise "$a/$f") <(normalise "$b/$f") | head -n 10 || true; bad=1
    fi
  done < <(cd "$a" && find . -type f | sort)
  if [ "$bad" -ne 0 ]; then echo "reference-outputs: $a and $b differ"; exit 1; fi
  echo "reference-outputs: $n files identical apart from git revision and timings"
}

case "${1:-}" in
  record) shift; record "$@" ;;
  compare) shift; compare "$@" ;;
  *) sed -n '2,15p' "$0" >&2; exit 2 ;;
esac
