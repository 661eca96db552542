#!/usr/bin/env bash
# Reproduces the UR-interface numbers of the closing note against the loopback simulator:
# run-ur drives ur-sim through the paper's experiment scenario at 125 and 500 Hz (latency,
# tracking next to the offline simulate run at the same T), then once per injected fault.
# Usage: scripts/ur-loopback.sh [OUT_DIR] (default runs/ur-loopback). Needs a built tree.
# LYAPAC_UR_NOMINAL_ARGS adds run-ur options to the fault-free runs (e.g.
# "--watchdog-ms 200" on a heavily loaded host).
set -uo pipefail
cd "$(dirname "$0")/.."
cli=./build/release/cli/lyapac
out="${1:-runs/ur-loopback}"
scenario=scenarios/paper-experiment.yaml
duration="${LYAPAC_UR_DURATION_S:-10}"
q0=2.0943951023931953,0,0,0,0,0
nominal="${LYAPAC_UR_NOMINAL_ARGS:-}"
mkdir -p "$out"

# shellcheck source=scripts/ur-sim-lib.sh
. scripts/ur-sim-lib.sh
start_sim() {  # start_sim NAME RATE [ur-sim args...]; sets SIM_PID, RTDE, SCRIPT
  local name=$1 rate=$2; shift 2
  ur_sim_start "$out/$name.sim.log" --rate "$rate" --q0 "$q0" --max-runtime-s 120 "$@"
}

stop_sim() { ur_sim_stop; }

run() {  # run NAME RATE CONTROLLER "run-ur extra args" [ur-sim args...]
  local name=$1 rate=$2 ctl=$3 extra=$4; shift 4
  start_sim "$name" "$rate" "$@"
  # shellcheck disable=SC2086
  "$cli" run-ur "$scenario" --robot 127.0.0.1 --rtde-port "$RTDE" --script-port "$SCRIPT" \
    --rate "$rate" --duration-s "$duration" --controller "$ctl" $extra --out "$out/$name" \
    > "$out/$name.run-ur.log" 2>&1
  echo "$name: exit $?"
  stop_sim
}

for rate in 125 500; do
  T=$(python3 -c "print(1/$rate)")
  # The paper's scenario is a UR10 (CB3); a CB3 does not run at 500 Hz, so at 500 Hz ur-sim
  # reports e-Series software and run-ur's pre-flight model check would refuse the pairing.
  pre=""
  if [ "$rate" = 500 ]; then pre="--no-preflight"; fi
  "$cli" simulate "$scenario" --set sample_time_s="$T" --duration-s "$duration" --controller clik \
    --out "$out/offline-clik-$rate" > /dev/null
  "$cli" simulate "$scenario" --set sample_time_s="$T" --duration-s "$duration" --controller ac \
    --out "$out/offline-ac-$rate" > /dev/null
  run "clik-$rate" "$rate" clik "$nominal $pre"
  run "ac-monitor-off-$rate" "$rate" ac "--monitor off $nominal $pre"
  run "ac-$rate" "$rate" ac "$nominal $pre"
done
run fault-disconnect 125 clik "" --fault disconnect@2s
run fault-stale 125 clik "" --fault stale@2s
run fault-delay-short 125 clik "" --fault delay@2s:5ms
run fault-delay-long 125 clik "" --fault delay@2s:50ms
run fault-lose 125 clik "" --fault lose@2s:3
run fault-protective-stop 125 clik "" --fault protective-stop@3s

python3 - "$out" <<'PY'
import csv, json, os, sys
out = sys.argv[1]
def load(name):
    p = os.path.join(out, name, "summary.json")
    return json.load(open(p)) if os.path.exists(p) else None
def enorm(name):
    rows = csv.DictReader(open(os.path.join(out, name, "steps.csv")))
    return {round(float(r["t"]), 6): float(r["e_norm"]) for r in rows}
print("\n| run | end | exit | cycles | late | skipped | latency p50/p99/max ms | rms e mm (offline) | final e mm (offline) | max ||e|-|e_off|| mm | stop |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for name in sorted(os.listdir(out)):
    if name.startswith("offline") or not os.path.isdir(os.path.join(out, name)):
        continue
    j = load(name)
    if not j:
        continue
    rate = int(j["rate_hz"])
    ctl = "clik" if name.startswith(("clik", "fault")) else "ac"
    off = load(f"offline-{ctl}-{rate}")
    diff = ""
    if off:
        a, b = enorm(name), enorm(f"offline-{ctl}-{rate}")
        d = [abs(v - b[t]) for t, v in a.items() if t in b]
        diff = f"{max(d) * 1e3:.3f}" if d else ""
    print(f"| {name} | {j['end_reason']} | {j['exit_status']} | {j['cycles']} | {j['late_cycles']} | "
          f"{j['skipped_packages']} | {j['latency_p50_ms']:.3f}/{j['latency_p99_ms']:.3f}/{j['latency_max_ms']:.3f} | "
          f"{j['rms_error_m'] * 1e3:.4f} ({off['rms_error_m'] * 1e3 if off else float('nan'):.4f}) | "
          f"{j['final_error_m'] * 1e3:.4f} ({off['final_error_m'] * 1e3 if off else float('nan'):.4f}) | {diff} | "
          f"{'yes' if j['stop_sent'] else 'no'}: {j['stop_detail'][:60]} |")
    if j["faults"]:
        print(f"|   faults | {'; '.join(j['faults'])[:200]} |")
PY
