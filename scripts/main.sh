#!/usr/bin/env bash
# Installs what is missing, builds lyapac in Release and runs the main job: the paper's
# simulation scenario end to end, writing its run directory (default runs/paper-sim).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh release
out="${1:-runs/paper-sim}"
./build/release/cli/lyapac simulate scenarios/paper-sim.yaml --out "$out"
