#!/usr/bin/env bash
# Installs what is missing, builds lyapac in Release and runs the main job: the paper's
# simulation scenario end to end — the certificate of the verified controller ac-certified
# (`lyapac certify`, re-checked independently with `certify --check`), then every controller,
# figures, the optimality gap, the verification sweep and the verdicts, writing the report
# (default runs/paper-sim/index.html and report.md; the certificate in runs/paper-sim-certificate).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh release
out="${1:-runs/paper-sim}"
cert="${out}-certificate"
lyapac=./build/release/cli/lyapac
# certify exits 1 when the certificate does not hold: that is a result the report shows, not a
# failure of the job; 2 (bad input) is.
status=0
"$lyapac" certify scenarios/paper-sim.yaml --out "$cert" --threads "$(nproc)" || status=$?
if [ "$status" -ge 2 ]; then exit "$status"; fi
status=0
"$lyapac" certify --check "$cert/certificate.json" || status=$?
if [ "$status" -ge 2 ]; then exit "$status"; fi
# ac-certified's correction toward the best-known optimum (lyapac train), shown in the report's
# ac-certified section beside the untrained controller, the filter alone and the prior.
"$lyapac" train scenarios/paper-sim.yaml --out "${out}-weights.json" --threads "$(nproc)"
"$lyapac" report scenarios/paper-sim.yaml --out "$out" --certificate "$cert/certificate.json" \
  --weights "${out}-weights.json"
