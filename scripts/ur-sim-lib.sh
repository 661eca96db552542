# Sourced by the loopback scripts (ur-loopback.sh, ride-through.sh): ur-sim on free ports.
# ur_sim_start LOG [ur-sim args...]: starts "$cli" ur-sim with its output in LOG, waits until it
# listens and sets SIM_PID, RTDE, SCRIPT and DASHBOARD (the ports it chose). ur_sim_stop ends it.
ur_sim_start() {
  local log=$1
  shift
  "$cli" ur-sim --rtde-port 0 --script-port 0 --dashboard-port 0 "$@" > "$log" 2>&1 &
  SIM_PID=$!
  for _ in $(seq 200); do
    if grep -q "listening" "$log" 2>/dev/null; then break; fi
    sleep 0.05
  done
  RTDE=$(sed -n 's/.*rtde \([0-9]*\), script.*/\1/p' "$log" | head -1)
  SCRIPT=$(sed -n 's/.*script \([0-9]*\), dashboard.*/\1/p' "$log" | head -1)
  DASHBOARD=$(sed -n 's/.*dashboard \([0-9]*\).*/\1/p' "$log" | head -1)
}

ur_sim_stop() {
  kill -TERM "$SIM_PID" 2>/dev/null
  wait "$SIM_PID" 2>/dev/null
}
