#!/usr/bin/env bash
# The fault-free loopback runs of issue 15: RUNS runs of DURATION seconds at each rate, run-ur
# (clik, run-ur's default watchdog unless LYAPAC_RIDE_ARGS says otherwise) against ur-sim on its
# wall clock, both on the circle of scenarios/ur5e-500hz.yaml from its start pose: 500 Hz with
# the UR5e (ur-sim --model ur5e), 125 Hz with the UR10 (--model ur10, --set robot.model=ur10).
# Not the paper's experiment at 125 Hz: its ellipse is centred on the base axis, so joint 1
# turns at 0.2 rad/s and 60 s need 12 rad, more than the UR10's [-2pi, 2pi] leaves from any
# start that meets the reference (every 60 s run of it stopped at 28.8 s, on ur-sim's
# joint-limit protective stop). The circle lies beside the base axis: joint 1 swings and returns.
# One table row per run from its summary.json: how it ended, cycles, bridged cycles, missed
# periods, the longest period, the simulator's late ticks, and the stop reason if any.
# Usage: scripts/ride-through.sh [--runs N] [--duration-s S] [--rates "500 125"] [--out DIR]
# (defaults 10, 60, "500 125", runs/ride-through). Needs a built tree (build/release).
# Exit status: the number of runs that did not complete.
set -uo pipefail
cd "$(dirname "$0")/.."
runs=10
duration=60
rates="500 125"
out=runs/ride-through
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs="$2"; shift 2 ;;
    --duration-s) duration="$2"; shift 2 ;;
    --rates) rates="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    *) echo "ride-through.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
cli=./build/release/cli/lyapac
[ -x "$cli" ] || { echo "ride-through.sh: no $cli (bash scripts/build.sh release)" >&2; exit 2; }
command -v jq >/dev/null || { echo "ride-through.sh: needs jq (apt-get install jq)" >&2; exit 2; }
# shellcheck source=scripts/ur-sim-lib.sh
. scripts/ur-sim-lib.sh
mkdir -p "$out"
failed=0
echo "| rate | run | end | exit | cycles | bridged | missed periods | period max ms | sim late ticks caught up | stop |"
echo "|---|---|---|---|---|---|---|---|---|---|"
scenario=scenarios/ur5e-500hz.yaml
# The scenario's initial_joint_positions_rad.
q0=0,-1.5707963267948966,1.5707963267948966,-1.5707963267948966,-1.5707963267948966,0
for rate in $rates; do
  case "$rate" in
    500) model=ur5e ;;
    125) model=ur10 ;;
    *) echo "ride-through.sh: rate $rate: expected 500 or 125" >&2; exit 2 ;;
  esac
  for ((i = 1; i <= runs; i++)); do
    name="$out/$rate-$i"
    rm -rf "$name" "$name.sim.log"
    ur_sim_start "$name.sim.log" --model "$model" --rate "$rate" --q0 "$q0" \
      --max-runtime-s "$((duration * 2 + 30))"
    # shellcheck disable=SC2086 # LYAPAC_RIDE_ARGS is a list of options
    "$cli" run-ur "$scenario" --robot 127.0.0.1 --rtde-port "$RTDE" --script-port "$SCRIPT" \
      --dashboard-port "$DASHBOARD" --rate "$rate" --duration-s "$duration" --controller clik \
      --set robot.model="$model" \
      ${LYAPAC_RIDE_ARGS:-} --out "$name" > "$name.run-ur.log" 2>&1
    code=$?
    ur_sim_stop
    late=$(sed -n 's/.*late ticks caught up \([0-9]*\).*/\1/p' "$name.sim.log" | tail -1)
    if [ -f "$name/summary.json" ]; then
      jq -r --arg r "$rate" --arg i "$i" --arg c "$code" --arg late "${late:--}" \
        '"| \($r) | \($i) | \(.end_reason) | \($c) | \(.cycles) | \(.bridged_cycles) | \(.missed_periods) | \(.period_max_ms * 10 | round / 10) | \($late) | \(if .end_reason == "completed" then "-" else .end_message end) |"' \
        "$name/summary.json"
    else
      echo "| $rate | $i | no summary | $code | | | | | ${late:--} | $(tail -1 "$name.run-ur.log") |"
    fi
    [ "$code" = 0 ] || failed=$((failed + 1))
  done
done
echo "ride-through: $failed of $(($(wc -w <<< "$rates") * runs)) runs did not complete"
exit "$failed"
