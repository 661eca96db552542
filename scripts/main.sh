#!/usr/bin/env bash
# Installs what is missing, builds lyapac in Release and runs the main job: the paper's
# simulation scenario end to end (every controller, figures, verdicts), writing its report
# (default runs/paper-sim/index.html and report.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh release
out="${1:-runs/paper-sim}"
./build/release/cli/lyapac report scenarios/paper-sim.yaml --out "$out"
